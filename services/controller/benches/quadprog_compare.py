"""Times quadprog (Goldfarb-Idnani dual active set, the algorithm of unitree_guide's
QuadProg++) on the exact problems of benches/qp.rs and checks it agrees with clarabel.

    QP_DUMP=/tmp/qp_problems.json cargo bench -p controller --bench qp
    .venv/bin/python services/controller/benches/quadprog_compare.py /tmp/qp_problems.json

Problem form (as clarabel's): min 1/2 x'Px + q'x  s.t.  G x <= h.
quadprog's form: min 1/2 x'Gx - a'x  s.t.  C'x >= b, so a = -q, C = -G', b = -h.
"""

import json
import sys
import time

import numpy as np
import quadprog

SAMPLES = 3000


def main(path):
    with open(path) as f:
        problems = json.load(f)
    for prob in problems:
        p = np.array(prob["P"], dtype=float)
        q = np.array(prob["q"], dtype=float)
        g = np.array(prob["G"], dtype=float)
        h = np.array(prob["h"], dtype=float)
        c_t, b = -g.T.copy(), -h
        times = []
        for _ in range(SAMPLES):
            a = -q
            t0 = time.perf_counter_ns()
            x = quadprog.solve_qp(p, a, c_t, b, 0)[0]
            times.append(time.perf_counter_ns() - t0)
        times.sort()
        diff = np.abs(x - np.array(prob["clarabel_x"])).max()
        print(
            f"{prob['name']:<18} quadprog p50 {times[len(times) // 2] / 1e3:6.1f} us  "
            f"p99 {times[int(len(times) * 0.99)] / 1e3:6.1f} us  "
            f"max |x_quadprog - x_clarabel| {diff:.1e} N"
        )


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "/tmp/qp_problems.json")
