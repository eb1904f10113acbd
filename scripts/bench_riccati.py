"""Median time of solve_nash_care against Drake's LinearQuadraticRegulator.

Usage: python scripts/bench_riccati.py [--repeats 30] [--sizes 7 14 28 56] [--players 2 3 4]
"""

import argparse
import warnings

from baxter_nash.analysis import bench, games, paper


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=30)
    ap.add_argument("--sizes", type=int, nargs="+", default=[7, 14, 28, 56],
                    help="numbers of joints (states = 2 x joints)")
    ap.add_argument("--players", type=int, nargs="+", default=[2, 3, 4])
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore")
    print("14-state paper game (alpha = %g):" % paper.ALPHA)
    hdr = f"{'n':>5} {'N':>3} {'method':>9} {'nash ms':>10} {'LQR ms':>9} {'ratio':>7} {'residual':>10} {'iter':>5}"
    print(hdr)
    for method in ("auto", "newton", "lyapunov", "dre"):
        r = bench.bench_row(games.paper_game(quiet=True), args.repeats if method != "dre" else 5,
                            method)
        print(f"{r['n']:>5} {r['N']:>3} {r['method']:>9} {r['nash_ms']:>10.3f} {r['lqr_ms']:>9.3f} "
              f"{r['ratio']:>7.2f} {r['residual']:>10.1e} {r['iterations']:>5}")
    print("\nGrowth with size (default weights tiled; method auto):")
    print(hdr)
    for nj in args.sizes:
        for N in args.players:
            game = bench.scaled_game(nj, N)
            reps = max(3, args.repeats // (1 + (nj * N) // 14))
            r = bench.bench_row(game, reps)
            print(f"{r['n']:>5} {r['N']:>3} {r['method']:>9} {r['nash_ms']:>10.3f} {r['lqr_ms']:>9.3f} "
                  f"{r['ratio']:>7.2f} {r['residual']:>10.1e} {r['iterations']:>5}", flush=True)


if __name__ == "__main__":
    main()
