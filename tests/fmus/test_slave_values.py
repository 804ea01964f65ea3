"""The slaves' value arrays (docs/binding.md): every Integer and Boolean variable lives in the slave's `integers`,
the array the binding reads and writes, under the slot its binding table names; a block of them is read and
written in one call (IntegerBlock)."""
import pytest

from qauv.fmus.slaves.qauv_navigation import COUNT_OUTPUTS, QAUVNavigation
from qauv.fmus.slaves.qauv_sensors import QAUVSensors
from qauv.navigation import FLAG_INPUTS


@pytest.mark.parametrize("cls", [QAUVSensors, QAUVNavigation])
def test_integer_and_boolean_variables_are_their_slots(cls):
    slave = cls(instance_name="values")
    reals, integers, rows = slave.binding_table()
    by_name = {v.name: v for v in cls.VARIABLES}
    slotted = [(label.split()[0], kind, slot) for _, kind, slot, _, label in rows if kind in "IB"]
    assert sorted(slot for *_, slot in slotted) == list(range(len(integers)))  # one slot each
    for name, kind, slot in slotted:
        assert integers[slot] == int(by_name[name].start)
        setattr(slave, name, 7 if kind == "I" else True)
        assert integers[slot] == (7 if kind == "I" else 1)
        integers[slot] = 0
        value = getattr(slave, name)
        assert value == 0 and type(value) is (int if kind == "I" else bool)
    assert reals is slave.reals


def test_a_block_reads_and_writes_consecutive_variables_in_one_call():
    slave = QAUVNavigation(instance_name="block")
    flags, counts = slave.integer_block(FLAG_INPUTS), slave.integer_block(COUNT_OUTPUTS)
    setattr(slave, FLAG_INPUTS[2], True)
    assert flags.read() == tuple(int(n == FLAG_INPUTS[2]) for n in FLAG_INPUTS)
    counts.write(range(3, 3 + len(COUNT_OUTPUTS)))
    assert [getattr(slave, n) for n in COUNT_OUTPUTS] == list(range(3, 3 + len(COUNT_OUTPUTS)))
    with pytest.raises(TypeError, match="declared one after the other"):
        slave.integer_block((FLAG_INPUTS[0], COUNT_OUTPUTS[0]))
    with pytest.raises(TypeError, match="declared one after the other"):
        slave.integer_block(("x",))  # a Real output
