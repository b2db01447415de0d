"""A user's own optimiser in agclab: a (1 + lambda) evolution strategy in 60 lines.

The optimiser is written against agclab's public ask/tell protocol
(``agclab.tuning.AskTell`` / ``AskTellSettings``, docs/tuning.md "Plugging in an
optimiser"): ``ask()`` returns a batch of candidates, ``tell(X, values)`` receives their
objective values, ``stop()`` may end the run early.  agclab does the rest: every batch
is one call of the batched simulator, the budget is counted exactly, and the runs go
into a resumable study folder (``runs.jsonl``), in worker processes or on Dask, exactly
as for agclab's own DE and PSO.

The algorithm: the first batch samples the box uniformly (most of seed-paper's PI + IPFC
box is unstable, so one point would rarely be a usable start); then each batch holds
``lambda = pop_size`` Gaussian mutations of the parent, with a step ``sigma`` (a fraction
of each variable's range) adapted by Rechenberg's 1/5 success rule once per batch.

Run it::

    python examples/custom_optimizer.py --controller pi --runs 4 --out results/es-pi
    agclab simulate --study seed-paper --controller pi --ipfc --params-file results/es-pi/best.json
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

from agclab.tuning import AskTellSettings


class OnePlusLambdaES:
    """(1 + lambda)-ES with the 1/5 success rule (the optimiser object: ask, tell, stop)."""

    def __init__(self, lower, upper, lam: int, sigma0: float, min_sigma: float, seed: int):
        self.lo, self.hi = np.asarray(lower, float), np.asarray(upper, float)
        self.lam, self.sigma, self.min_sigma = lam, sigma0, min_sigma
        self.rng = np.random.default_rng(seed)  # all of the run's randomness
        self.parent, self.f_parent = None, np.inf

    def ask(self) -> np.ndarray:
        D = self.lo.size
        if self.parent is None:  # first batch: uniform in the box
            return self.lo + self.rng.random((self.lam, D)) * (self.hi - self.lo)
        step = self.sigma * (self.hi - self.lo) * self.rng.standard_normal((self.lam, D))
        return np.clip(self.parent + step, self.lo, self.hi)

    def tell(self, X: np.ndarray, values: np.ndarray) -> None:
        i = int(np.argmin(values))
        success = values[i] < self.f_parent
        if self.parent is None or success:
            self.parent, self.f_parent = X[i].copy(), float(values[i])
        if self.parent is not None and np.isfinite(self.f_parent):
            # 1/5 rule per batch: grow the step after a success, shrink it otherwise
            self.sigma *= np.exp(0.8) if success else np.exp(-0.2)
            self.sigma = min(self.sigma, 0.5)

    def stop(self) -> bool:
        return self.sigma < self.min_sigma


@dataclasses.dataclass(frozen=True)
class OnePlusLambdaSettings(AskTellSettings):
    """Settings of the ES; ``pop_size`` (lambda), ``max_evaluations`` and ``target`` come
    from ``AskTellSettings``.  The family name registers it (study.json, runs.jsonl)."""

    family = "one-plus-lambda-es"

    sigma0: float = 0.2
    min_sigma: float = 1e-6

    def make(self, lower, upper, seed):
        return OnePlusLambdaES(lower, upper, self.pop_size, self.sigma0, self.min_sigma, seed)


def main(argv=None) -> int:
    import agclab as ag
    from agclab.tuning import build_problem, run_study

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--controller", default="pi", choices=("i", "pi", "pid", "fpid"))
    ap.add_argument("--runs", type=int, default=4)
    ap.add_argument("--max-evaluations", type=int, default=5050)
    ap.add_argument("--pop", type=int, default=50)
    ap.add_argument("--horizon", type=float, default=50.0)
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=None)
    ap.add_argument("--resume", action="store_true")
    a = ap.parse_args(argv)

    problem = build_problem(ag.load_builtin("seed-paper"), ag.controller_class(a.controller), facts=True,
                            horizon=a.horizon)
    settings = OnePlusLambdaSettings(pop_size=a.pop, max_evaluations=a.max_evaluations)
    study = run_study(problem, settings=settings, runs=a.runs, seed=a.seed, out=a.out, resume=a.resume,
                      workers=a.workers)
    s = study.summary
    print(f"{settings.label}: {s.n} runs, best {s.best:.6g}, median {s.median:.6g}, "
          f"{study.evaluations} evaluations, {study.wall_s:.1f} s")
    if a.out:
        print(f"best gains: {a.out}/best.json")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
