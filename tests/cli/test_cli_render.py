"""hybridpm render: a recording drawn as a GIF or a PNG sequence, and one-line errors."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image
from support import DEFAULT, perturbed

from hybridpm import inverse_kinematics
from hybridpm.cli.main import main
from hybridpm.io.ikd import format_ikd, sample_rows
from hybridpm.render.drawing import draw_poses

MACHINE = perturbed(DEFAULT, 3)


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def recording(tmp_path):
    """A 1 s recording of a perturbed machine moving along x: 11 samples, 0.1 s apart."""
    times = np.arange(11) / 10.0
    poses = np.tile(MACHINE.reset_pose, (11, 1))
    poses[:, 0] = np.linspace(0.0, 400.0, 11)
    path = tmp_path / "run.ikd"
    rows = sample_rows(times, poses, inverse_kinematics(MACHINE, poses))
    path.write_text(format_ikd(MACHINE, rows))
    return path


def frames_of(path) -> list[np.ndarray]:
    gif = Image.open(path)
    out = []
    for k in range(gif.n_frames):
        gif.seek(k)
        out.append(np.asarray(gif.convert("RGB"), dtype=int))
    return out


def test_a_recording_becomes_a_gif_of_the_asked_frames_and_size(capsys, recording, tmp_path):
    out = tmp_path / "made" / "run.gif"
    code, text, err = run(capsys, "render", recording, "-o", out, "--frames", 6, "--size", 96, 72)
    assert code == 0 and err == ""
    assert text.startswith(f"wrote {out}: 6 frames of 96 x 72 px")
    gif = Image.open(out)
    assert gif.n_frames == 6 and gif.size == (96, 72)
    # 6 frames over 1 s play at the recording's speed: 0.2 s each.
    assert gif.info["duration"] == 200
    frames = frames_of(out)
    # Each frame draws the sample at its time (the last at or before t = k / 5 s: 2 k),
    # on the recording's own construction: the same as drawing those poses directly.
    poses = np.tile(MACHINE.reset_pose, (11, 1))
    poses[:, 0] = np.linspace(0.0, 400.0, 11)
    direct = list(draw_poses(MACHINE, poses[::2], 96, 72, [f"t = {k / 5:.2f} s" for k in range(6)]))
    for frame, image in zip(frames, direct, strict=True):
        # GIF frames are quantised to 256 colours: close, not equal.
        assert np.mean(np.abs(frame - image)) < 4.0
    # The platform moves: consecutive frames differ.
    assert all(np.mean(np.abs(a - b)) > 0.5 for a, b in zip(frames[:-1], frames[1:], strict=True))


def test_a_numbered_png_path_writes_one_png_a_frame(capsys, recording, tmp_path):
    pattern = tmp_path / "frames" / "%04d.png"
    code, text, err = run(
        capsys, "render", recording, "-o", pattern, "--frames", 3, "--size", 64, 80
    )
    assert code == 0 and err == ""
    written = sorted((tmp_path / "frames").iterdir())
    assert [p.name for p in written] == ["0000.png", "0001.png", "0002.png"]
    for path in written:
        image = Image.open(path)
        assert image.format == "PNG" and image.size == (64, 80)
    assert str(written[0]) in text and str(written[-1]) in text


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--size", "10", "64"], "width (px) must be a whole number from 64 to 4096, got 10"),
        (["--frames", "1"], "frames must be a whole number from 2 to 300"),
        (["--frames", "300", "--size", "4096", "4096"], "at most 2 at this size"),
        (["--fps", "0"], "frame rate must be from 1 to 50 fps"),
        (["--stroke", "2000"], "the following arguments are required: --inner-radius"),
    ],
)
def test_bad_options_are_one_line_errors_with_exit_2(capsys, recording, tmp_path, extra, message):
    code, out, err = run(capsys, "render", recording, "-o", tmp_path / "a.gif", *extra)
    assert code == 2 and out == "" and message in err and err.count("\n") == 1
    assert not (tmp_path / "a.gif").exists()


def test_bad_files_and_outputs_are_one_line_errors_with_exit_2(capsys, recording, tmp_path):
    bad = tmp_path / "bad.ikd"
    bad.write_text("# hybridpm ikd 1\n0 1 2 three\n")
    empty = tmp_path / "empty.ikd"
    empty.write_text(format_ikd(MACHINE, np.zeros((0, 13))))
    cases = [
        (bad, tmp_path / "a.gif", f"{bad}: line"),
        (empty, tmp_path / "a.gif", "holds no samples"),
        (tmp_path / "missing.ikd", tmp_path / "a.gif", "missing.ikd"),
        (recording, tmp_path / "a.mp4", "-o must end in .gif"),
        (recording, tmp_path / "still.png", "one frame-number field such as %04d"),
    ]
    for source, target, message in cases:
        code, out, err = run(capsys, "render", source, "-o", target)
        assert code == 2 and out == "", err
        assert message in err and err.startswith("hybridpm: error: ") and err.count("\n") == 1
    assert list(tmp_path.glob("a.*")) == [] and not (tmp_path / "still.png").exists()


def test_help_is_plain_text_with_an_example(capsys):
    with pytest.raises(SystemExit):
        main(["render", "--help"])
    text = capsys.readouterr().out
    assert "hybridpm render run.ikd -o run.gif" in text and "``" not in text
