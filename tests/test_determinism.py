"""benchmarks/determinism.py: the hashes name the part that differs, and on the CPU one
executable repeats bit for bit (learning included), also against a second invocation."""

import json

import flax.struct
import jax.numpy as jnp
import pytest
from helpers import one_sentence_exit

pytestmark = pytest.mark.slow  # every test here compiles a whole training program or rollout


@pytest.fixture(scope="module")
def determinism():
    from mjx_quad.run import reproducibility as determinism

    return determinism


@flax.struct.dataclass
class Pair:
    agent: dict
    progress: jnp.ndarray
    env_state: None = None


def test_the_first_differing_chunk_and_part_are_named(determinism):
    same = Pair(agent={"w": jnp.ones(3)}, progress=jnp.zeros(2))
    other = same.replace(progress=jnp.array([0.0, 1e-7]))
    a, b = determinism.part_hashes(same), determinism.part_hashes(other)
    assert set(a) == {"agent", "progress"}  # a None field is left out
    assert a["agent"] == b["agent"] and a["progress"] != b["progress"]
    assert determinism.first_difference([a, a], [a, a]) is None
    assert determinism.first_difference([a, a, b], [a, b, b]) == {"chunk": 2, "parts": ["progress"]}


def test_one_executable_repeats_bit_for_bit_on_the_cpu(determinism, tmp_path, capsys):
    argv = [
        *("--seeds", "1", "--num-envs", "2", "--chunk-steps", "10", "--chunks", "2"),
        *("--repeats", "2", "--random-steps", "10", "--episode-steps", "10"),
        *("--buffer-size", "100"),
    ]
    first = determinism.main([*argv, "--out", str(tmp_path / "a.json")])
    assert first["identical"] and first["differences_from_repeat_1"] == [None]
    assert len(first["repeats"][0]["hashes"]) == 2
    assert {"agent", "buffer", "env_state", "progress"} <= set(first["repeats"][0]["hashes"][1])
    # learning starts at chunk 1's last step (10 random steps of 2 envs): the agent moves on
    hashes = first["repeats"][0]["hashes"]
    assert hashes[0]["agent"] != hashes[1]["agent"]
    second = determinism.main(
        [
            *argv,
            "--repeats",
            "1",
            "--out",
            str(tmp_path / "b.json"),
            "--against",
            str(tmp_path / "a.json"),
        ]
    )
    assert second["against"]["first"] is None
    assert json.loads((tmp_path / "b.json").read_text())["against"]["first"] is None
    assert capsys.readouterr().out.strip().endswith("): none")
    # a run with other flags is refused before anything runs, in one sentence
    other_flags = [*argv, "--buffer-size", "200", "--against", str(tmp_path / "a.json")]
    assert "ran with other flags (buffer_size)" in one_sentence_exit(
        capsys, determinism.main, other_flags
    )


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--policy", "trot"], "unknown policy 'trot'"),
        (["--chunks", "0"], "--chunks must be at least 1"),
        (["--against", "/nonexistent.json"], "--against /nonexistent.json is not the JSON of"),
    ],
)
def test_bad_flags_fail_with_one_sentence(determinism, capsys, argv, message):
    assert one_sentence_exit(capsys, determinism.main, argv).startswith(f"error: {message}")
