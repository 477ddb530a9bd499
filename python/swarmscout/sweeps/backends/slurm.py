"""The ``slurm`` backend: tasks run on Dask workers that SLURM jobs start (``dask-jobqueue``).

[`SlurmExecutor`][swarmscout.sweeps.backends.slurm.SlurmExecutor] starts a Dask scheduler in this process and submits ``jobs`` batch jobs
with ``sbatch`` (``dask_jobqueue.SLURMCluster``); each job runs ``processes`` single-threaded
Dask worker processes that connect back to the scheduler and run tasks. At the end the jobs are
cancelled. Options left at ``None`` take the value of the ``jobqueue.slurm`` section of the Dask
configuration (``~/.config/dask/jobqueue.yaml``), where a site may keep its defaults.

The results folder must be on a file system that the compute nodes share with this machine:
workers write the task files. A worker job that is cancelled (``scancel``, pre-emption, end of
walltime) loses only its running tasks, which the scheduler gives to other workers; if every job
is gone, the same number of jobs is submitted again, up to ``resubmit`` times. If the client
itself is killed, rerun the same command: finished tasks are kept.

See ``docs/scaling.md`` for the commands on a real cluster.
"""

from __future__ import annotations

import logging
import shutil
import subprocess
import time
from collections.abc import Sequence
from typing import Any, Callable, Iterator, TypeVar

from ...errors import SwarmscoutError
from .dask import DaskExecutor, _import_distributed

T = TypeVar("T")
R = TypeVar("R")

#: The sbatch job name of the worker jobs (``squeue -n swarmscout`` lists them).
JOB_NAME = "swarmscout"


def _import_jobqueue() -> Any:
    try:
        import dask_jobqueue
    except ImportError:
        raise SwarmscoutError(
            "the slurm backend needs `dask-jobqueue`, which is not installed",
            "pip install 'swarmscout[dask]' (dask[distributed] and dask-jobqueue)",
        ) from None
    if shutil.which("sbatch") is None:
        raise SwarmscoutError(
            "the slurm backend submits jobs with `sbatch`, which is not on PATH",
            "run the sweep on a machine of the SLURM cluster (a login node), "
            "or use --backend dask --scheduler ADDRESS",
        )
    return dask_jobqueue


class _SubmitFailed(RuntimeError):
    """sbatch refused a worker job (its message is kept and shown by the executor)."""


def _not_submit_failure(record: logging.LogRecord) -> bool:
    """A log filter: drop the traceback the event loop logs for a refused job."""
    return not (record.exc_info and isinstance(record.exc_info[1], _SubmitFailed))


def _job_class(jobqueue: Any, errors: list[str]) -> Any:
    """dask-jobqueue's SLURM job, keeping the message of every ``sbatch`` that failed in
    ``errors`` (dask-jobqueue only logs it, with a traceback, and the cluster then waits for
    workers that never come)."""
    for name in ("tornado.application", "asyncio", "distributed.deploy.spec"):
        logger = logging.getLogger(name)
        if _not_submit_failure not in logger.filters:
            logger.addFilter(_not_submit_failure)

    class Job(jobqueue.SLURMCluster.job_cls):  # type: ignore[misc, name-defined]
        async def _submit_job(self, script_filename: str) -> Any:
            try:
                return await super()._submit_job(script_filename)
            except RuntimeError as err:
                text = str(err)
                errors.append(text.split("stderr:", 1)[-1].strip() or text)
                raise _SubmitFailed(errors[-1]) from None

    return Job


class SlurmExecutor(DaskExecutor):
    """Runs tasks on Dask workers started by SLURM batch jobs.

    Args:
        jobs: batch jobs to keep running.
        cores: cores per job (``--cpus-per-task``); default the Dask configuration, else 1.
        processes: worker processes per job (default ``cores``: one single-threaded worker per
            core, and the engine runs one thread per task).
        memory: memory per job (``--mem``), e.g. ``"4GB"``; default the configuration, else 2GB.
        walltime: time limit of each job, ``HH:MM:SS`` (``-t``).
        partition: the partition (queue) to submit to (``-p``).
        account: the account to charge (``-A``).
        job_extra: further ``#SBATCH`` options, e.g. ``["--qos=short", "--constraint=intel"]``.
        setup: shell lines run at the start of each job, before the workers start, e.g.
            ``["module load python/3.11", "source ~/venvs/swarmscout/bin/activate"]``.
        python: the Python of the nodes that has swarmscout (default: this one's path, right
            when the nodes see the same file system; set it, or activate one in ``setup``).
        interface: network interface that the scheduler and workers use (e.g. ``ib0``).
        local_directory: worker scratch space on the node (e.g. ``$TMPDIR``).
        log_directory: folder for the jobs' stdout/stderr files (``JOB_NAME-JOBID.out``).
        death_timeout: seconds a worker waits for a lost scheduler before it exits (and its job
            ends), so that jobs of a killed client do not hold the allocation long.
        start_timeout: seconds to wait for the first worker while a job is running before the
            sweep fails; pending jobs are waited for as long as SLURM keeps them.
        resubmit: how many times the jobs are submitted again when all of them have ended.
        retries: retries of a task that raised.
        cluster_options: further keyword arguments of ``dask_jobqueue.SLURMCluster``.
    """

    name = "slurm"

    def __init__(
        self,
        jobs: int = 1,
        cores: int | None = None,
        processes: int | None = None,
        memory: str | None = None,
        walltime: str | None = None,
        partition: str | None = None,
        account: str | None = None,
        job_extra: Sequence[str] = (),
        setup: Sequence[str] = (),
        python: str | None = None,
        interface: str | None = None,
        local_directory: str | None = None,
        log_directory: str | None = None,
        death_timeout: float = 60.0,
        start_timeout: float = 300.0,
        resubmit: int = 3,
        retries: int = 3,
        **cluster_options: Any,
    ) -> None:
        jobqueue = _import_jobqueue()
        distributed = _import_distributed()
        import dask

        if int(jobs) < 1:
            raise SwarmscoutError(f"--jobs `{jobs}` is not allowed", "submit at least 1 job")
        cores = int(cores or dask.config.get("jobqueue.slurm.cores") or 1)
        processes = int(processes or dask.config.get("jobqueue.slurm.processes") or cores)
        if cores < 1 or processes < 1 or processes > cores:
            raise SwarmscoutError(f"--cores {cores} with {processes} processes per job is not allowed",
                                  "give cores >= 1 and at most one worker process per core")
        options: dict[str, Any] = {
            "cores": cores,
            "processes": processes,
            "memory": memory or dask.config.get("jobqueue.slurm.memory") or "2GB",
            "job_name": JOB_NAME,
            "job_extra_directives": [*dask.config.get("jobqueue.slurm.job-extra-directives", []), *job_extra],
            "job_script_prologue": [
                *dask.config.get("jobqueue.slurm.job-script-prologue", []),
                *setup,
                f"export SWARMSCOUT_THREADS={max(1, cores // processes)}",
            ],
            "death_timeout": death_timeout,
            "scheduler_options": {"dashboard_address": ":0"},
        }
        given = {"walltime": walltime, "queue": partition, "account": account, "python": python,
                 "interface": interface, "local_directory": local_directory, "log_directory": log_directory}
        options.update({k: v for k, v in given.items() if v is not None})
        options.update(cluster_options)
        self._submit_errors: list[str] = []
        options.setdefault("job_cls", _job_class(jobqueue, self._submit_errors))
        self.retries = retries
        self.jobs = int(jobs)
        self.start_timeout = float(start_timeout)
        self.resubmit = int(resubmit)
        self.log_directory = log_directory
        self._own_client = True
        try:
            self._cluster = jobqueue.SLURMCluster(silence_logs=logging.ERROR, **options)
        except (ValueError, TypeError) as err:
            raise SwarmscoutError(f"the SLURM cluster options are not accepted: {err}",
                                  "see `swarmscout sweep --help` and docs/scaling.md") from None
        try:
            self._cluster.scale(jobs=self.jobs)
            self.client = distributed.Client(self._cluster)
        except Exception as err:  # an sbatch that failed at once leaves the cluster unstarted
            self._cluster.close()
            self._raise_submit_errors()
            raise SwarmscoutError(f"the SLURM cluster did not start: {err}",
                                  "check that this machine reaches the SLURM controller (sinfo)") from None
        self.engine_threads = max(1, cores // processes)

    def _raise_submit_errors(self) -> None:
        """sbatch's own message, once it refused a worker job."""
        if self._submit_errors:
            raise SwarmscoutError(
                f"sbatch refused the worker job: {self._submit_errors[0]}",
                "check that this machine can submit jobs (sinfo, SLURM_CONF, --partition, --account), "
                "or use --backend dask --scheduler ADDRESS",
            )

    def job_script(self) -> str:
        """The batch script submitted for each job (as ``sbatch`` receives it)."""
        return self._cluster.job_script()

    def job_ids(self) -> list[str]:
        """SLURM ids of the jobs this executor submitted (running, pending or ended)."""
        return [j.job_id for j in self._cluster.workers.values() if getattr(j, "job_id", None)]

    def _live_jobs(self) -> dict[str, str]:
        """Job id -> state (``PENDING``, ``RUNNING``, ...) of the submitted jobs still known to SLURM."""
        ids = self.job_ids()
        if not ids:
            return {}
        out = subprocess.run(["squeue", "-h", "-o", "%i %T", "-j", ",".join(ids)],
                             capture_output=True, text=True, check=False).stdout
        return dict(line.split(None, 1) for line in out.splitlines() if line.strip())

    def describe(self) -> str:
        """One line for messages: where the tasks run."""
        return f"slurm ({self.jobs} jobs, scheduler {self._cluster.scheduler_address})"

    def _workers(self) -> int:
        return len(self.client.scheduler_info(n_workers=-1).get("workers", {}))

    def _check_jobs(self, state: dict[str, float]) -> None:
        """Resubmit the jobs when none is left; fail when workers never come."""
        self._raise_submit_errors()
        now = time.monotonic()
        if now - state["checked"] < 2.0:
            return
        state["checked"] = now
        if self._workers():
            state["running_since"] = float("inf")
            return
        live = self._live_jobs()
        if not live:
            if state["resubmitted"] >= self.resubmit:
                raise SwarmscoutError(
                    f"the SLURM jobs ended {self.resubmit + 1} times without workers left to run the tasks"
                    + self._log_hint(),
                    "finished tasks are kept: rerun the same command to resume",
                )
            state["resubmitted"] += 1
            self._cluster.scale(jobs=0)
            self._cluster.sync(self._cluster._correct_state)
            self._cluster.scale(jobs=self.jobs)
            return
        if any(s == "RUNNING" for s in live.values()):
            state["running_since"] = min(state["running_since"], now)
            if now - state["running_since"] > self.start_timeout:
                raise SwarmscoutError(
                    f"SLURM jobs {', '.join(live)} run but no Dask worker connected within "
                    f"{self.start_timeout:g} s" + self._log_hint(),
                    "check the job's environment set-up (--setup): swarmscout must import on the node, "
                    "and the node must reach this machine (--interface)",
                )

    def _log_hint(self) -> str:
        return f" (job logs in {self.log_directory})" if self.log_directory else " (pass --log-directory to keep job logs)"

    def map_tasks(self, fn: Callable[[T], R], tasks: Sequence[T]) -> Iterator[R]:
        """Run ``fn(task)`` for every task; yield each result when it is done (any order)."""
        distributed = _import_distributed()
        futures = [self.client.submit(fn, t, pure=False, retries=self.retries) for t in tasks]
        state = {"checked": 0.0, "running_since": float("inf"), "resubmitted": 0}
        pending = set(futures)
        try:
            while pending:
                try:
                    done, pending = distributed.wait(pending, timeout=2.0, return_when="FIRST_COMPLETED")
                except TimeoutError:
                    done = set()
                for fut in done:
                    yield self._result(distributed, fut)
                if pending:
                    self._check_jobs(state)
        finally:
            self.client.cancel([f for f in futures if not f.done()])

    def close(self) -> None:
        """Release what this executor started (never a client or cluster it was only given)."""
        self.client.close()
        self._cluster.close()  # cancels the jobs (scancel)
