"""What the legs' floor contacts cost per env step: the packaged contact pairs against others.

Variants of `xml/planar_quadruped.xml` that differ only in their floor pairs, written to a
temporary folder: `shanks` (the package's: shanks and torso, 10 contact slots), `feet` (foot
spheres and torso, 6 slots: no knee contacts) and `legs` (shanks, thighs and torso, the authors'
set, 18 slots). For each batch size, a jitted `lax.scan` of `--steps` control steps of
`vmap(env.step)` per variant: the highly structured policy trotting with the hand-set action,
and the direct policy under random torques (which falls, so knees and torso touch the floor).
Each program is compiled ahead of time and warmed up; the variants are then timed in turn,
`--repeats` rounds, so that they share the machine's state; medians are reported with the ratio
to `shanks`.

    python benchmarks/contact_cost.py --batch-sizes 1,64,1024
"""

import argparse
import json
import re
import statistics
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

import jax
import jax.numpy as jnp

from mjx_quad.errors import exit_bad_input, exit_unless_path_kind
from mjx_quad.run.measuring import comma_list
from mjx_quad.sim import robot
from mjx_quad.sim.controllers import planner
from mjx_quad.sim.env import EnvConfig, QuadrupedEnv
from mjx_quad.sim.rollout import reset_batch

LEGS = robot.LEGS


def variants(folder: Path) -> dict[str, Path]:
    """The packaged XML and two variants with other floor pairs, written to `folder`."""
    source = robot.DEFAULT_XML.read_text()
    pattern = r'    <pair name="floor_shank_\w+" geom1="floor" geom2="shank_\w+"/>\n'
    if len(re.findall(pattern, source)) != len(LEGS):
        raise SystemExit("error: the packaged XML no longer has one shank pair per leg.")
    pairs = {
        "feet": "".join(
            f'    <pair name="floor_foot_{leg}" geom1="floor" geom2="foot_{leg}"/>\n'
            for leg in LEGS
        ),
        "legs": "".join(
            f'    <pair name="floor_{part}_{leg}" geom1="floor" geom2="{part}_{leg}"/>\n'
            for leg in LEGS
            for part in ("thigh", "shank")
        ),
    }
    paths = {"shanks": robot.DEFAULT_XML}
    for name, text in pairs.items():
        first = re.search(pattern, source).start()
        body = re.sub(pattern, "", source)
        paths[name] = folder / f"{name}.xml"
        paths[name].write_text(body[:first] + text + body[first:])
    return paths


def program(xml: Path, policy: str, batch: int, steps: int):
    """(compiled scan of `steps` batched control steps, its initial arguments)."""
    physics = robot.PhysicsConfig(xml_path=str(xml))
    env = QuadrupedEnv(EnvConfig(policy=policy, early_stop=False, physics=physics))
    states = reset_batch(env, jax.random.PRNGKey(0), batch)
    trot = planner.reference_action()

    def run(states, key):
        def body(states, k):
            if policy == "highly_structured":
                action = jnp.broadcast_to(trot, (batch, 16))
            else:
                action = jax.random.uniform(k, (batch, env.action_size), minval=-1, maxval=1)
            return jax.vmap(env.step)(states, action), None

        return jax.lax.scan(body, states, jax.random.split(key, steps))[0]

    key = jax.random.PRNGKey(1)
    return jax.jit(run).lower(states, key).compile(), (states, key)


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--batch-sizes", default="1,64", help="comma list")
    p.add_argument("--steps", type=int, default=100, help="control steps per timed call")
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--out", default="results/contact_cost.json")
    args = p.parse_args(argv)
    args.batch_sizes = comma_list("--batch-sizes", args.batch_sizes)
    if args.steps < 1 or args.repeats < 1:
        exit_bad_input("--steps and --repeats must be positive")
    return args


def main(argv: Sequence[str] | None = None) -> None:
    args = parse_args(argv)
    exit_unless_path_kind("--out", args.out, "file")
    rows = []
    with tempfile.TemporaryDirectory() as folder:
        paths = variants(Path(folder))
        for batch in args.batch_sizes:
            for policy in ("highly_structured", "direct"):
                programs = {n: program(p, policy, batch, args.steps) for n, p in paths.items()}
                for compiled, inputs in programs.values():
                    jax.block_until_ready(compiled(*inputs))
                times = {name: [] for name in programs}
                for _ in range(args.repeats):
                    for name, (compiled, inputs) in programs.items():
                        start = time.perf_counter()
                        jax.block_until_ready(compiled(*inputs))
                        times[name].append((time.perf_counter() - start) / args.steps)
                ms = {name: 1e3 * statistics.median(t) for name, t in times.items()}
                rows.append({"batch": batch, "policy": policy, "ms_per_control_step": ms})
                print(
                    f"batch {batch} {policy}: "
                    + ", ".join(f"{n} {v:.3f} ms" for n, v in ms.items()),
                    flush=True,
                )
    device = jax.devices()[0].device_kind
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"device": device, "steps": args.steps, "rows": rows}, indent=1))
    print(f"device: {device}; ms per control step (x shanks); full results in {out}")
    print("| batch | policy | shanks (package) | feet only | shanks + thighs (authors') |")
    print("|---|---|---|---|---|")
    for r in rows:
        ms = r["ms_per_control_step"]
        cells = [f"{ms['shanks']:.3f}"] + [
            f"{ms[n]:.3f} ({ms[n] / ms['shanks']:.2f})" for n in ("feet", "legs")
        ]
        print(f"| {r['batch']} | {r['policy']} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
