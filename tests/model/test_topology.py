"""Ports, nodes, spaces and link(): which ports are joined, in file order as
FINESSE 3, with link()'s automatic space names and lengths."""

from __future__ import annotations

import pytest

from modesim.api import parse
from modesim.model.core import Link


def test_space_statement_joins_two_ports():
    model = parse("l l1\nm m1 R=0.5 T=0.5\ns s1 l1.p1 m1.p1 L=2.5 nr=1.44\n")
    assert model.links == (Link("s1", ("l1", "p1"), ("m1", "p1")),)
    s1 = model.components["s1"]
    assert (s1.params["L"], s1.params["nr"]) == (2.5, 1.44)
    assert model.link_of("m1", "p1") == (model.links[0], ("l1", "p1"))
    assert model.link_of("m1", "p2") is None


def test_nodes_are_two_per_port_of_every_component():
    model = parse("l l1\nm m1\nbs b1\ns s1 l1.p1 m1.p1\n")
    nodes = model.nodes()
    assert nodes[:4] == ("l1.p1.i", "l1.p1.o", "m1.p1.i", "m1.p1.o")
    assert len(nodes) == 2 * (1 + 2 + 4)


def test_link_chains_fresh_components_p2_to_p1():
    model = parse(
        "l l1\nm ITM T=0.014 L=0\nm ETM T=5u L=0\nlens f1 2\nlink(l1, ITM, 4k, ETM, f1)\n"
    )
    assert model.links == (
        Link("l1_p1__ITM_p1", ("l1", "p1"), ("ITM", "p1")),
        Link("ITM_p2__ETM_p1", ("ITM", "p2"), ("ETM", "p1")),
        Link("ETM_p2__f1_p1", ("ETM", "p2"), ("f1", "p1")),
    )
    lengths = [model.components[k.space].params["L"] for k in model.links]
    assert lengths == [0.0, 4000.0, 0.0]
    # The automatic spaces are components of kind space, declared at the link().
    names = list(model.components)
    assert names.index("l1_p1__ITM_p1") == names.index("f1") + 1


def test_link_uses_explicit_ports_and_nodes():
    model = parse("l l1\nbs BS\nm m1\nm m2\nlink(l1, BS.p1, BS.p3, 1, m1)\nlink(BS.p2.o, 2, m2)\n")
    assert model.links == (
        Link("l1_p1__BS_p1", ("l1", "p1"), ("BS", "p1")),
        Link("BS_p3__m1_p1", ("BS", "p3"), ("m1", "p1")),
        Link("BS_p2__m2_p1", ("BS", "p2"), ("m2", "p1")),
    )


def test_link_picks_the_first_unconnected_port_at_the_time_of_the_link():
    # s1 takes m1.p1 first; link() then uses m1.p2 (file order, as FINESSE 3).
    model = parse("l l1\nm m1\nm m2\ns s1 l1.p1 m1.p1\nlink(m1, 3, m2)\n")
    assert model.links[1] == Link("m1_p2__m2_p1", ("m1", "p2"), ("m2", "p1"))


def test_link_lengths_are_expressions_with_references():
    model = parse("var d 0.25\nl l1\nm m1\nm m2\nlink(l1, 2*d, m1, d+m1.T, m2)\n")
    lengths = [model.components[k.space].params["L"] for k in model.links]
    assert lengths == [0.5, 0.75]


def test_link_skips_a_component_repeated_back_to_back():
    model = parse("l l1\nm m1\nlink(l1, m1, m1)\n")
    assert len(model.links) == 1


def test_spaces_may_come_before_the_components_they_join():
    model = parse("s s1 l1.p1 m1.p1 L=1\nl l1\nm m1\n")
    assert model.links == (Link("s1", ("l1", "p1"), ("m1", "p1")),)


def test_detector_given_a_port_reads_its_input_node():
    model = parse("l l1\nm m1\npd P m1.p1\npd Q m1.p2.o\n")
    assert model.detectors["P"].node == "m1.p1.i"
    assert model.detectors["Q"].node == "m1.p2.o"


@pytest.mark.parametrize("kind", ["gauss g1 {n} w0=1m z=0", "cav c1 m1.p2.o via={n}"])
def test_sources_take_full_nodes(kind):
    text = "l l1\nm m1 R=0.9 T=0.1\nm m2 R=0.9 T=0.1\nlink(l1, m1, 1, m2)\n"
    model = parse(text + kind.format(n="m2.p1.i") + "\n")
    src = next(iter(model.gauss.values() or model.cavities.values()))
    assert "m2.p1.i" in (getattr(src, "node", None), getattr(src, "via", None))


def test_cavity_source_port_means_its_output_node():
    model = parse("m m1 R=0.9 T=0.1\nm m2 R=0.9 T=0.1\nlink(m1, 1, m2)\ncav c1 m1.p2\n")
    c1 = model.cavities["c1"]
    assert (c1.source, c1.via, c1.priority) == ("m1.p2.o", None, 0.0)
