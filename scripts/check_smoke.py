"""Check the tables of the CI smoke sweeps against literature values (physics.md section 7).

Usage: python scripts/check_smoke.py CRITICAL.h5 FREQUENCY.h5
"""

import sys

import numpy as np

from rodsweep import store


def main(critical: str, frequency: str) -> int:
    problems = []
    t, _ = store.read_table(critical)
    for i in range(len(t["run_id"])):
        ref = {"none": 40.05, "stokes": 52.0}[t["drag"][i]]
        tol = 0.01 if t["method"][i] == "linear" else 0.025
        got = t["F_cr_norm"][i]
        ok = t["status"][i] == "done" and t["onset"][i] == "hopf" and abs(got / ref - 1) < tol
        ok = ok and bool(t["accuracy"][i])     # every F_cr says how accurate it is
        print(f"critical {t['drag'][i]:7s} {t['method'][i]:9s} F_cr L^3/EI = {got:8.3f} "
              f"(literature {ref}) {'ok' if ok else 'FAIL'}")
        problems += [] if ok else [f"critical row {i}"]
    f, _ = store.read_table(frequency)
    for i in range(len(f["run_id"])):
        ok = (f["status"][i] == "done" and f["quality"][i] == "periodic"
              and abs(f["frequency_hz"][i] * f["period_zc"][i] - 1) < 5e-3
              and abs(f["power_balance"][i]) < 0.01)
        print(f"frequency {f['bc'][i]:10s} f = {f['frequency_hz'][i]:.5f} Hz, "
              f"1/T_zc = {1 / f['period_zc'][i]:.5f} Hz, power balance {f['power_balance'][i]:+.1e} "
              f"{'ok' if ok else 'FAIL'}")
        problems += [] if ok else [f"frequency row {i}"]
    if not np.all(np.isfinite(f["frequency_hz"])):
        problems.append("a frequency is missing")
    print("smoke tables:", "ok" if not problems else "FAILED: " + ", ".join(problems))
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:3]))
