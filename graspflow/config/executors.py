"""Where a stage's independent jobs run: joblib worker processes on this machine, or a Dask scheduler."""

from __future__ import annotations

import warnings
from collections.abc import Callable, Iterator, Sequence
from typing import Annotated, Literal

from pydantic import Field

from graspflow.config.types import StrictModel


class JoblibExecutor(StrictModel):
    kind: Literal["joblib"] = "joblib"
    workers: int = Field(2, ge=1)


class DaskExecutor(StrictModel):
    kind: Literal["dask"]
    address: str = Field(description="scheduler address, e.g. tcp://10.0.0.5:8786")


Executor = Annotated[JoblibExecutor | DaskExecutor, Field(discriminator="kind")]


def map_jobs(
    executor: JoblibExecutor | DaskExecutor,
    function: Callable,
    jobs: Sequence[tuple],
    progress: Callable[[Iterator], Iterator] = lambda items: items,
) -> list:
    """``[function(*job) for job in jobs]``, in order, on the executor's workers (one job per task)."""
    if isinstance(executor, DaskExecutor):
        from distributed import Client

        with Client(executor.address, timeout="10s") as client:
            futures = client.map(lambda job: function(*job), jobs, pure=False)
            return [future.result() for future in progress(iter(futures))]
    if executor.workers == 1:
        return [function(*job) for job in progress(iter(jobs))]
    from joblib import Parallel, delayed

    runner = Parallel(n_jobs=executor.workers, return_as="generator", batch_size=1)
    with warnings.catch_warnings():
        # loky replaces a worker whose memory grew (a MuJoCo scene's renderer, say) and hands its jobs to the
        # new one; every result still comes back, so its notice is no news to the user.
        warnings.filterwarnings("ignore", message="A worker stopped while some jobs were given", category=UserWarning)
        return list(progress(iter(runner(delayed(function)(*job) for job in jobs))))
