"""The model benchmark builds each named config, and a config with overrides as a variant beside it."""

from boxmap.benches.model import net_and_criterion
from boxmap.model.boxmap import count_parameters


def test_a_model_name_may_carry_overrides():
    net, _ = net_and_criterion("small")
    plain, _ = net_and_criterion("small,model.net.door_map=false")
    assert net.door_map_head is not None and plain.door_map_head is None
    assert count_parameters(net) - count_parameters(plain) == count_parameters(net.door_map_head)
