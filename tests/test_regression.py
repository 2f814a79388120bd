"""Every recorded output is reproduced (tests/regression.py says how they were recorded)."""

import numpy as np
import pytest
import regression


def test_hawkmoth_outputs_unchanged(hawkmoth, trim):
    regression.assert_matches(regression.hawkmoth_values(hawkmoth, trim))


def test_samara_outputs_unchanged():
    regression.assert_matches(regression.samara_values())


def test_a_changed_output_is_caught():
    """The comparison can fail: a 1e-8 relative change of one entry exceeds the tolerance."""
    values = regression.load()
    bumped = {"trim_u": values["trim_u"] * (1.0 + 1e-8 * (np.arange(values["trim_u"].size) == 0))}
    with pytest.raises(AssertionError, match="trim_u"):
        regression.assert_matches(bumped)
