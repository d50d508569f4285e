"""The error hierarchy: builtin bases, data carried, one line, and survival across processes."""

from __future__ import annotations

import pickle

import pytest

from mrr_toolkit.errors import ConfigError, InfeasibleError, InputFileError, MRRError


@pytest.mark.parametrize("error,base", [
    (ConfigError("a.yaml", "modules[2].gear_ratio", 0.5, "must be >= 1"), ValueError),
    (InputFileError("a.yaml", "no such file"), OSError),
    (InfeasibleError("j3", "sensor", "the sensor error alone prevents it"), ValueError),
])
def test_errors_are_builtins_with_one_line_that_pickle(error, base):
    assert isinstance(error, MRRError) and isinstance(error, base)
    assert "\n" not in str(error)
    again = pickle.loads(pickle.dumps(error))
    assert type(again) is type(error) and str(again) == str(error)
    assert vars(again) == vars(error)


def test_messages_name_the_field_and_what_is_allowed():
    assert str(ConfigError("a.yaml", "modules[2].gear_ratio", 0.5, "must be >= 1")) == \
        "a.yaml: modules[2].gear_ratio = 0.5: must be >= 1"
    assert str(InputFileError("a.yaml", "no such file")) == "a.yaml: no such file"
    assert str(InfeasibleError("j3", "sensor", "too noisy")) == "joint j3: sensor: too noisy"
