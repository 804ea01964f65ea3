"""FMU instances kept between the runs of one process and reset for the next, instead of loaded again.

A host that runs many systems of the same FMUs (a sweep's worker) would
otherwise load each FMU's binary through fmpy, look up its functions and
instantiate it once per run. An InstancePool keeps the instances of a run that
ended normally: each is terminated (fmi2Terminate) and reset (fmi2Reset,
fmi3Reset), which returns it to the state after instantiation (FMI 2.0 §4.2.4:
every variable at its start value), and the next run of the same extracted FMU
under the same instance name takes it. An instance of a run that failed, or
whose reset fails, is freed, as without a pool.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

from qauv.cosim.engine.instance import Instance

if TYPE_CHECKING:
    from os import PathLike

    from qauv.cosim.engine.plan import InstancePlan


class InstancePool:
    """Idle instances by (extracted folder, instance name, GUID); `take` one for a run, `give` it back after."""

    def __init__(self) -> None:
        self.idle: dict[tuple[str, str, str | None], list[Instance]] = {}  # key -> idle instances
        # id(instance) -> key, of the instances taken from this pool
        self.keys: dict[int, tuple[str, str, str | None]] = {}
        self.created = self.reused = 0

    def take(self, plan_instance: InstancePlan, directory: str | PathLike[str]) -> Instance:
        """An Instance of `plan_instance` (plan.PlanInstance) from the FMU extracted in `directory`: a reset idle
        one when there is one, else a new one."""
        key = str(directory), plan_instance.name, plan_instance.model.guid
        if self.idle.get(key):
            self.reused += 1
            return self.idle[key].pop()
        self.created += 1
        instance = Instance(plan_instance, directory)
        self.keys[id(instance)] = key
        return instance

    def give(self, instance: Instance, finished: bool) -> None:
        """After a run: keep `instance` for the next one if the run `finished` and it terminates and resets with
        status ok or warning, else free it (Instance.free)."""
        key = self.keys.get(id(instance))
        if key is None or not finished or instance.fatal or not _reset(instance):
            self.keys.pop(id(instance), None)
            instance.free(terminate=finished)
            return
        instance.log.clear()
        self.idle.setdefault(key, []).append(instance)

    def close(self) -> None:
        """Free every idle instance."""
        for instances in self.idle.values():
            for instance in instances:
                instance.free(terminate=False)
        self.idle.clear()
        self.keys.clear()


def _reset(instance: Instance) -> bool:
    """fmi2Terminate (fmi3Terminate), then fmi2Reset (fmi3Reset); whether both returned ok or warning."""
    try:
        instance.slave.terminate()
        instance.slave.reset()
    except Exception:  # fmpy raises on a status above warning: the instance is freed instead
        return False
    return True
