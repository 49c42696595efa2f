#!/usr/bin/env python3
"""Same-law benchmark: rasp's generated C against CasADi's generated C.

For each model, `rasp emit --lang casadi` writes the law as a CasADi SX
script and `rasp emit --lang c` writes rasp's C. This script builds the
law's `u(x)` from the CasADi script, applies `casadi.cse`, generates
CasADi's C, compiles both with `gcc -O2` into one harness, and times both
in one process on the same 1024 states drawn uniformly (seeded) from the
model's simulation box, alternating which goes first in each round. It
prints the median ns per evaluation of each over the rounds, the ratio,
and the largest relative difference of `u` between the two.

Not run by CI or the tests (it needs CasADi: `pip install casadi`).

    python3 scripts/casadi_bench.py [MODELS...] [--rounds N] [--rasp PATH]
"""

import argparse
import importlib.util
import os
import random
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
DEFAULT_MODELS = [
    "examples/poly4.rasp",
    "examples/dubins-guided.rasp",
    "examples/arm2-searched.rasp",
]
STATES = 1024
SEED = 20261216

HARNESS = r"""
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "ID_controller.h"
#include "cas_law.h"
#include "states.h"

static double now_ns(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec * 1e9 + (double)t.tv_nsec;
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double u_rasp[NSTATES][ID_NU];
static double u_cas[NSTATES][ID_NU];
static int status[NSTATES];

static void run_rasp(void)
{
    int i;
    for (i = 0; i < NSTATES; ++i) {
        status[i] = ID_control(STATES_X[i], u_rasp[i]);
    }
}

static casadi_int *iw;
static casadi_real *w;
static const casadi_real **arg;
static casadi_real **res;

static void run_casadi(void)
{
    int i;
    for (i = 0; i < NSTATES; ++i) {
        arg[0] = STATES_X[i];
        res[0] = u_cas[i];
        cas_law(arg, res, iw, w, 0);
    }
}

int main(int argc, char **argv)
{
    int rounds = argc > 1 ? atoi(argv[1]) : 201;
    casadi_int n_arg, n_res, n_iw, n_w;
    double *t_rasp = malloc(sizeof(double) * rounds);
    double *t_cas = malloc(sizeof(double) * rounds);
    double worst = 0.0;
    int r, i, j, compared = 0;
    cas_law_work(&n_arg, &n_res, &n_iw, &n_w);
    arg = malloc(sizeof(*arg) * (n_arg > 1 ? n_arg : 1));
    res = malloc(sizeof(*res) * (n_res > 1 ? n_res : 1));
    iw = malloc(sizeof(*iw) * (n_iw > 1 ? n_iw : 1));
    w = malloc(sizeof(*w) * (n_w > 1 ? n_w : 1));
    /* warm-up */
    run_rasp();
    run_casadi();
    for (r = 0; r < rounds; ++r) {
        double t0, t1, t2;
        if (r % 2 == 0) {
            t0 = now_ns(); run_rasp(); t1 = now_ns(); run_casadi(); t2 = now_ns();
            t_rasp[r] = (t1 - t0) / NSTATES;
            t_cas[r] = (t2 - t1) / NSTATES;
        } else {
            t0 = now_ns(); run_casadi(); t1 = now_ns(); run_rasp(); t2 = now_ns();
            t_cas[r] = (t1 - t0) / NSTATES;
            t_rasp[r] = (t2 - t1) / NSTATES;
        }
    }
    for (i = 0; i < NSTATES; ++i) {
        double norm = 0.0, err = 0.0;
        if (status[i] != 0) {
            continue;
        }
        for (j = 0; j < ID_NU; ++j) {
            if (fabs(u_rasp[i][j]) > norm) norm = fabs(u_rasp[i][j]);
            if (fabs(u_rasp[i][j] - u_cas[i][j]) > err) err = fabs(u_rasp[i][j] - u_cas[i][j]);
        }
        if (!(err <= norm * 1e300)) {
            err = norm = 1.0;
        }
        if (norm > 0.0 && err / norm > worst) worst = err / norm;
        ++compared;
    }
    qsort(t_rasp, rounds, sizeof(double), cmp);
    qsort(t_cas, rounds, sizeof(double), cmp);
    printf("%.2f %.2f %.3e %d\n", t_rasp[rounds / 2], t_cas[rounds / 2], worst, compared);
    return 0;
}
"""


def sh(cmd, cwd=None):
    out = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)
    if out.returncode not in (0,):
        sys.exit("failed: %s\n%s%s" % (" ".join(cmd), out.stdout, out.stderr))
    return out.stdout


def load(path):
    spec = importlib.util.spec_from_file_location("law", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def bench(model, rasp, rounds, cc):
    import casadi as ca

    work = tempfile.mkdtemp(prefix="rasp-casadi-")
    sh([rasp, "emit", model, "--lang", "casadi", "-o", work])
    sh([rasp, "emit", model, "--lang", "c", "-o", work])
    script = [f for f in os.listdir(work) if f.endswith("_casadi.py")][0]
    ident = script[: -len("_casadi.py")]
    mod = load(os.path.join(work, script))
    x, _eta, _v, _a, _alpha, u, _psi = mod.build()
    fn = ca.Function("cas_law", [x], [ca.cse(u)])
    cg = ca.CodeGenerator("cas_law.c", {"with_header": True})
    cg.add(fn)
    cg.generate(work + os.sep)
    rng = random.Random(SEED)
    with open(os.path.join(work, "states.h"), "w") as f:
        f.write("#define NSTATES %d\n" % STATES)
        f.write("static const double STATES_X[NSTATES][%d] = {\n" % len(mod.BOX))
        for _ in range(STATES):
            xs = [rng.uniform(lo, hi) for lo, hi in mod.BOX]
            f.write("    {%s},\n" % ", ".join(v.hex() for v in xs))
        f.write("};\n")
    with open(os.path.join(work, "harness.c"), "w") as f:
        f.write(HARNESS.replace("ID", ident))
    exe = os.path.join(work, "harness")
    sh([cc, "-O2", "-c", ident + "_controller.c", "-o", "rasp.o"], cwd=work)
    sh([cc, "-O2", "-c", "cas_law.c", "-o", "cas.o"], cwd=work)
    sh([cc, "-O2", "-std=c99", "harness.c", "rasp.o", "cas.o", "-lm", "-o", exe], cwd=work)
    t_rasp, t_cas, worst, compared = sh([exe, str(rounds)]).split()
    return ident, float(t_rasp), float(t_cas), float(worst), int(compared)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("models", nargs="*", default=DEFAULT_MODELS)
    p.add_argument("--rounds", type=int, default=201)
    p.add_argument("--rasp", default=os.path.join(ROOT, "target", "release", "rasp"))
    p.add_argument("--cc", default=os.environ.get("CC", "gcc"))
    a = p.parse_args()
    import casadi

    print("CasADi %s, %s -O2, %d states, %d alternating rounds (medians)" % (
        casadi.__version__, a.cc, STATES, a.rounds))
    print()
    print("| law | CasADi ns (median) | rasp ns (median) | rasp / CasADi | max rel. diff of u | states compared |")
    print("|---|---:|---:|---:|---:|---:|")
    for model in a.models:
        ident, t_rasp, t_cas, worst, compared = bench(
            os.path.join(ROOT, model) if not os.path.isabs(model) else model,
            a.rasp, a.rounds, a.cc)
        print("| %s | %.1f | %.1f | %.2f | %.1e | %d |" % (
            ident, t_cas, t_rasp, t_rasp / t_cas, worst, compared))
        sys.stdout.flush()


if __name__ == "__main__":
    main()
