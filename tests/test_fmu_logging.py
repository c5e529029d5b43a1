"""What reaches the importer's logger (issue 24.3), FMI 2 and FMI 3.

FMI 3.0.2 section 2.3.1: with loggingOn = fmi3False "the logMessage callback function must not be
called by the FMU"; logMessage "must only be called for log categories that were enabled" by
fmi3SetDebugLogging (which switches the named categories, all of them for nCategories = 0) or by
loggingOn. FMI 2.0.5 section 2.1.3: for Warning and Error "the logger was called" whatever
loggingOn, a Discard's message is for debug mode only, and loggingOn switches the categories
useful for debugging (section 2.1.5): so with loggingOn = false an FMI 2 instance reports its
warnings and errors only.

One scenario provokes a message of every category: an importer's tolerance of 1 (ignored, a
Warning), the tolerance chosen (logEvents), a doStep the solver cannot complete (Discard) and a
refused set (Error).
"""

from __future__ import annotations

import itertools

import pytest

from test_fmu_robustness import DISCARD, ERROR, OK, WARNING, Instance, unzipped  # noqa: F401

CATEGORIES = ("logEvents", "logStatusWarning", "logStatusDiscard", "logStatusError")
#: the category of a message of each status
OF_STATUS = {OK: "logEvents", WARNING: "logStatusWarning", DISCARD: "logStatusDiscard",
             ERROR: "logStatusError"}


def scenario(inst: Instance) -> None:
    """A message of every category, where it is enabled."""
    assert inst.set({"solver.tolerance": 1e-14}) == OK
    assert inst.enter_init(start=1e12, tolerance=1.0) <= WARNING  # ignored (fmpy: no status)
    assert inst.exit_init() == OK                          # logs the tolerance it uses
    assert inst.step(1e12, 1e-3) == DISCARD                # steps below 1e-14 of the time
    assert inst.set_real(["spider.mass"], [2e-6]) == ERROR  # fixed after initialization


def received(inst: Instance, since: int = 0) -> set[str]:
    """The categories of the messages logged since `since`, each checked against its status."""
    for status, category, message in inst.log[since:]:
        assert category == OF_STATUS[status], (status, category, message)
    return {category for _, category, _ in inst.log[since:]}


@pytest.mark.parametrize("version", [2, 3])
def test_only_enabled_categories_reach_the_logger(unzipped, version):
    """Every subset of the four categories, enabled by setDebugLogging after all were switched
    off: exactly the enabled ones arrive (none at all for the empty set), also after a reset."""
    for n in range(len(CATEGORIES) + 1):
        for enabled in itertools.combinations(CATEGORIES, n):
            inst = Instance(unzipped[version], logging_on=True)
            try:
                assert inst.call("setDebugLogging", False, []) == OK  # nCategories 0: all off
                if enabled:
                    assert inst.call("setDebugLogging", True, list(enabled)) == OK
                mark = len(inst.log)
                scenario(inst)
                assert received(inst, mark) == set(enabled), enabled
                assert inst.call("reset") == OK
                mark = len(inst.log)
                scenario(inst)
                assert received(inst, mark) == set(enabled), f"after reset: {enabled}"
            finally:
                inst.free()


@pytest.mark.parametrize("version", [2, 3])
def test_logging_off_at_instantiation(unzipped, version):
    """loggingOn = false: no callback at all in FMI 3; warnings and errors only in FMI 2."""
    inst = Instance(unzipped[version], logging_on=False)
    try:
        scenario(inst)
        expected = set() if version == 3 else {"logStatusWarning", "logStatusError"}
        assert received(inst) == expected
    finally:
        inst.free()


@pytest.mark.parametrize("version", [2, 3])
def test_enabling_one_category_enables_that_one(unzipped, version):
    """loggingOn = false, then setDebugLogging(true, {"logStatusWarning"}): the warnings arrive,
    logEvents and Discard messages do not (FMI 2 reports its errors as well)."""
    inst = Instance(unzipped[version], logging_on=False)
    try:
        assert inst.call("setDebugLogging", True, ["logStatusWarning"]) == OK
        scenario(inst)
        expected = {"logStatusWarning"} | ({"logStatusError"} if version == 2 else set())
        assert received(inst) == expected
    finally:
        inst.free()


@pytest.mark.parametrize("version", [2, 3])
def test_the_declared_categories_are_the_ones_the_fmu_knows(unzipped, version):
    """modelDescription.xml's LogCategories are what setDebugLogging accepts, one by one; any
    other name is refused and changes nothing."""
    declared = [c.name for c in unzipped[version].md.logCategories]
    assert sorted(declared) == sorted(CATEGORIES)
    inst = Instance(unzipped[version], logging_on=False)
    try:
        for category in declared:
            assert inst.call("setDebugLogging", True, [category]) == OK
        assert inst.call("setDebugLogging", False, ["logEvents", "logStatusFrozen"]) == ERROR
        assert received(inst) == {"logStatusError"}  # still on: the refused call changed nothing
    finally:
        inst.free()
