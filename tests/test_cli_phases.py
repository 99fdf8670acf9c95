"""The contact-phase line of ``geardyn orbit`` / ``simulate`` (issue 23): the JSON field
``chatter_cut`` counts chatter sequences accumulated (resolved to their accumulation point),
not cut ones, and sliding phases are shown where a model slides."""

from __future__ import annotations

from geardyn.cli.common import contact_phases_line


def test_each_phase_named_and_counted():
    line = contact_phases_line({"sticking": 2, "sliding": 3, "chatter_cut": 1})
    assert line == ("  2 sticking phases, 3 sliding phases, 1 chatter sequences accumulated "
                    "(resolved to their accumulation point)")
    assert "cut" not in line


def test_only_the_phases_that_occur():
    assert contact_phases_line({"sticking": 0, "sliding": 4, "chatter_cut": 0}) == \
        "  4 sliding phases"
    assert contact_phases_line({"sticking": 0, "sliding": 0, "chatter_cut": 0}) == ""
    assert contact_phases_line({"sticking": None, "sliding": None, "chatter_cut": None}) == ""
