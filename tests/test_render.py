"""`python -m mjx_quad.analysis.render`: offscreen pictures of a trained run, on this machine's
CPU."""

import sys

import numpy as np
from helpers import one_sentence_exit
from PIL import Image

from mjx_quad.analysis import render


def test_a_run_is_drawn_as_a_filmstrip_and_a_gif_of_the_right_size(cli_runs, tmp_path, capsys):
    out = tmp_path / "render"
    argv = [str(cli_runs["highly_structured"]), "--out", str(out), "--speeds", "2,4"]
    argv += ["--seconds", "0.2", "--fps", "10", "--width", "64", "--height", "48", "--frames", "3"]
    assert render.main(argv) == 0
    strip = np.asarray(Image.open(out / "filmstrip.png"))
    assert strip.shape == (2 * 48, 3 * 64, 3)  # a row per speed, three poses each
    assert strip.std() > 10  # not blank: robot, floor and sky differ
    gif = Image.open(out / "gait.gif")
    assert gif.n_frames == 2 * 3  # 0.2 s at 10 frames/s: the start and 2 more, per speed
    assert "6 frames at 2 speeds" in capsys.readouterr().out


def test_a_folder_without_a_trained_policy_is_one_sentence(tmp_path, capsys):
    message = one_sentence_exit(capsys, lambda: sys.exit(render.main([str(tmp_path)])))
    assert "holds no best_policy/" in message
    message = one_sentence_exit(
        capsys, lambda: sys.exit(render.main([str(tmp_path), "--speeds", "x"]))
    )
    assert "--speeds must be a comma list of numbers" in message
