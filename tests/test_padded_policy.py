"""The padded policy (`policies.padded_policy`): the direct and structured policies as one action
space of 20, the member a traced value, the unused actions masked before the critics and the
buffer. Held here: each member decodes as its own policy does; a member's networks start as its
own program's, zero-padded; with the same batch a masked update is the member's own update and
leaves the padding at zero (the study checks that a padded program's trained actors kept it,
tests/test_study_run.py)."""

import jax
import numpy as np
import pytest

from mjx_quad.analysis.study import protocol
from mjx_quad.errors import ConfigError
from mjx_quad.learn.agents import td3
from mjx_quad.learn.agents.types import Transition
from mjx_quad.learn.config import TrainConfig
from mjx_quad.run.cli_config import parse_overrides
from mjx_quad.run.validation import validate
from mjx_quad.sim import physics_backend, policies

PAIR = "direct+structured"
OBS = 26
SIZES = (8, 20)
# no target smoothing noise: its draws have the padded shape, so only without it do a padded
# update and the member's own update see the same numbers
SMALL = td3.TD3Config(actor_hidden=(16,), critic_hidden=(16,), batch_size=8, policy_noise=0.0)


def test_each_member_decodes_as_its_own_policy():
    spec = policies.get_policy(PAIR)
    assert spec.action_size == 20 and spec.action_names == policies.STRUCTURED_NAMES
    action = np.random.default_rng(0).uniform(-1, 1, 20).astype(np.float32)
    q = np.random.default_rng(1).uniform(-1, 1, 8).astype(np.float32)
    qd = np.random.default_rng(2).uniform(-5, 5, 8).astype(np.float32)
    for member, name in enumerate(("direct", "structured")):
        own = policies.get_policy(name)
        law, period = spec.decode(action, 2.0, 0.0, 0, member)
        expected, _ = own.decode(action[: own.action_size], 2.0, 0.0, 0)
        np.testing.assert_array_equal(law(q, qd), expected(q, qd))
        assert period is None
        mask = np.asarray(spec.action_mask(member))
        assert mask.tolist() == [1.0] * own.action_size + [0.0] * (20 - own.action_size)
    assert np.asarray(policies.get_policy("direct").action_mask()).tolist() == [1.0] * 8


@pytest.mark.parametrize(
    "names, message",
    [
        (("direct", "highly_structured"), "no gait clock"),
        (("direct", "direct"), "two or more distinct members"),
    ],
)
def test_a_padded_policy_of_unlike_members_is_refused(names, message):
    with pytest.raises(ValueError, match=message):
        policies.padded_policy(names)


def test_the_command_line_refuses_a_padded_policy_the_study_accepts():
    with pytest.raises(ConfigError, match="only the study runs"):
        parse_overrides([f"policy={PAIR}"])
    assert validate(TrainConfig(policy=PAIR)).algorithm == "td3"
    with pytest.raises(ConfigError, match="no gait clock"):
        validate(TrainConfig(policy="direct+highly_structured"))


def _leaves(tree) -> list[np.ndarray]:
    return [np.asarray(x) for x in jax.tree.leaves(tree)]


def test_a_members_networks_are_its_own_zero_padded():
    key = jax.random.PRNGKey(3)
    for member, size in enumerate(SIZES):
        padded = td3.init_member(key, OBS, SIZES, member, SMALL)
        own = td3.init(key, OBS, size, SMALL)
        cut = td3.member_actor(padded.actor_params, size)
        for a, b in zip(_leaves(cut), _leaves(own.actor_params), strict=True):
            np.testing.assert_array_equal(a, b)
        out = padded.actor_params["params"]["mlp"]["layer_1"]
        assert not np.any(out["kernel"][:, size:]) and not np.any(out["bias"][size:])
        first = padded.critic_params["params"]["ensemble"]["mlp"]["layer_0"]["kernel"]
        own_first = own.critic_params["params"]["ensemble"]["mlp"]["layer_0"]["kernel"]
        np.testing.assert_array_equal(first[:, : OBS + size], own_first)
        assert not np.any(first[:, OBS + size :])


def test_a_masked_update_is_the_members_own_update():
    rng = np.random.default_rng(4)
    batch = Transition(
        obs=rng.normal(size=(8, OBS)).astype(np.float32),
        action=rng.uniform(-1, 1, (8, 8)).astype(np.float32),
        reward=rng.normal(size=8).astype(np.float32),
        next_obs=rng.normal(size=(8, OBS)).astype(np.float32),
        terminated=np.zeros(8, np.float32),
    )
    padded_batch = batch.replace(action=np.pad(batch.action, ((0, 0), (0, 12))))
    key, update_key = jax.random.PRNGKey(5), jax.random.PRNGKey(6)
    mask = policies.get_policy(PAIR).action_mask(0)

    @jax.jit
    def both(key, update_key):
        own, padded = td3.init(key, OBS, 8, SMALL), td3.init_member(key, OBS, SIZES, 0, SMALL)
        for _ in range(2):  # a critic step, then a critic and an actor step
            own, _ = td3.update(own, batch, update_key, SMALL)
            padded, _ = td3.update(padded, padded_batch, update_key, SMALL, action_mask=mask)
        return own, padded

    own, padded = both(key, update_key)
    assert int(padded.steps) == 2
    cut = td3.member_actor(padded.actor_params, 8)
    for a, b in zip(_leaves(cut), _leaves(own.actor_params), strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-5, atol=1e-6)
    out = padded.actor_params["params"]["mlp"]["layer_1"]
    assert not np.any(out["kernel"][:, 8:])  # the masked outputs' weights stay zero
    first = padded.critic_params["params"]["ensemble"]["mlp"]["layer_0"]["kernel"]
    own_first = own.critic_params["params"]["ensemble"]["mlp"]["layer_0"]["kernel"]
    np.testing.assert_allclose(first[:, : OBS + 8], own_first, rtol=1e-5, atol=1e-6)
    assert not np.any(first[:, OBS + 8 :])


@pytest.mark.parametrize(
    "flags, expected",
    [
        ((), ["direct+structured", "highly_structured"]),
        (("--policies", "highly_structured,structured,direct"), ["highly_structured", PAIR]),
        (("--separate-programs",), ["direct", "structured", "highly_structured"]),
        (("--policies", "structured,highly_structured"), ["structured", "highly_structured"]),
    ],
)
def test_the_study_trains_both_td3_policies_in_one_program_unless_told(flags, expected):
    assert protocol.programs(protocol.parse_args(list(flags))) == expected


def test_a_padded_programs_groups_are_each_members_in_turn():
    args = protocol.parse_args(["--variants", "box=wide,noise=0.3", "--seeds", "2"])
    groups = protocol.program_groups(args, PAIR)
    assert [(p, name, g.member) for p, name, g in groups] == [
        ("direct", "no_early_stop", 0),
        ("direct", "early_stop", 0),
        ("direct", "early_stop_noise_0.3", 0),
        ("structured", "no_early_stop", 1),
        ("structured", "early_stop", 1),
        ("structured", "early_stop_box_wide", 1),
        ("structured", "early_stop_noise_0.3", 1),
    ]


def test_overlapped_compiles_are_refused_under_warp(capsys):
    if not physics_backend.warp_installed():
        pytest.skip("warp-lang is not installed (the test extra installs it)")
    args = protocol.parse_args(["--overlap-compile", "--physics-impl", "warp"])
    with pytest.raises(SystemExit) as exit_info:
        protocol.check_args(args)
    err = capsys.readouterr().err.strip()
    assert exit_info.value.code == 2 and "cannot run under MJX-Warp" in err and "\n" not in err
