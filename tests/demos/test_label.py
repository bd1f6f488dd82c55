"""`visreward demos label` (the self-contained labelling page, driven in a real headless
Chromium) and `visreward demos relabel`.

The browser test uses Debian's ``chromium`` through Playwright (never a downloaded browser)
and is skipped, with the launch error, where it cannot start. Set
``VISREWARD_LABEL_SCREENSHOT=/some/file.png`` to keep its screenshot of the page.
"""

from __future__ import annotations

import json
import os
import shutil
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from visreward.classifiers import SuccessClassifier, build_model, train_classifier
from visreward.cli import main
from visreward.demos.dataset import load_dataset, save_dataset
from visreward.demos.importer import import_recordings
from visreward.demos.label import suggest_first_success

from ..classifiers.helpers import FAST_TRAIN, TINY_FAST
from .recordings import square_frames, write_labels, write_video

N, A_FIRST, B_FIRST = 12, 6, 4
CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu",
                 "--disable-background-networking", "--disable-component-update",
                 "--disable-sync", "--no-first-run"]


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """(dataset, its videos): a.mp4 succeeds from frame 6 on, b.mp4 from frame 4 on."""
    d = tmp_path_factory.mktemp("label")
    src = d / "videos"
    src.mkdir()
    write_video(src / "a.mp4", square_frames(N, first_success=A_FIRST))
    write_video(src / "b.mp4", square_frames(N, first_success=B_FIRST))
    labels = write_labels(d / "labels.json", {"a": {"first_success": A_FIRST},
                                              "b": {"first_success": B_FIRST}})
    return save_dataset(import_recordings(src, "my-robot", labels), d / "robot.h5"), src


@pytest.fixture(scope="module")
def classifier(recorded: tuple[Path, Path], tmp_path_factory: pytest.TempPathFactory) -> Path:
    train = {**FAST_TRAIN, "epochs": 12, "lr": 2e-2, "val_fraction": 0.0}
    clf, _ = train_classifier(load_dataset(recorded[0]), TINY_FAST, seed=0, **train)
    return clf.save(tmp_path_factory.mktemp("clf") / "robot-fast.pt")


def _page_data(html: str) -> dict[str, Any]:
    start = html.index('<script id="data" type="application/json">') + 42
    return json.loads(html[start:html.index("</script>", start)])


def test_suggest_first_success() -> None:
    assert suggest_first_success(np.array([0.9, 0.9, 0.9]), 0.5) == 0
    assert suggest_first_success(np.array([0.1, 0.1]), 0.5) is None
    # one early blip and one late dip do not move the step
    assert suggest_first_success(np.array([0.1, 0.8, 0.1, 0.1, 0.9, 0.2, 0.9, 0.9]), 0.5) == 4


def test_page_is_self_contained(recorded: tuple[Path, Path], classifier: Path, tmp_path: Path,
                                capsys: pytest.CaptureFixture[str]) -> None:
    ds_path, _ = recorded
    page = tmp_path / "page.html"
    assert main(["demos", "label", str(ds_path), "--classifier", str(classifier),
                 "--out", str(page)]) == 0
    html = page.read_text()
    data = _page_data(html)
    assert [e["name"] for e in data["episodes"]] == ["a", "b"]
    for e in data["episodes"]:
        assert len(e["frames"]) == len(e["prob"]) == N
        assert all(f.startswith("data:image/jpeg;base64,") for f in e["frames"])
    assert data["episodes"][0]["labels"] == [int(t >= A_FIRST) for t in range(N)]
    clf = SuccessClassifier.load(classifier)
    frames = load_dataset(ds_path).episodes[0].frames
    assert data["episodes"][0]["suggested"] == suggest_first_success(clf.predict(frames),
                                                                     clf.threshold)
    # nothing is fetched: no links, no remote sources, no requests
    for needle in ("<link", 'src="http', "fetch(", "XMLHttpRequest", "import("):
        assert needle not in html
    assert html.count("http") == html.count("http://www.w3.org/2000/svg")  # SVG namespace

    other = SuccessClassifier.from_model(build_model(TINY_FAST), arch="tiny",
                                         task={"name": "other", "camera": None})
    other.save(tmp_path / "other.pt")
    capsys.readouterr()
    assert main(["demos", "label", str(ds_path), "--classifier", str(tmp_path / "other.pt"),
                 "--out", str(tmp_path / "x.html")]) == 2
    assert "trained for task 'other', not 'my-robot'" in capsys.readouterr().err
    assert not (tmp_path / "x.html").exists()


def test_relabel(recorded: tuple[Path, Path], tmp_path: Path,
                 capsys: pytest.CaptureFixture[str]) -> None:
    ds_path = shutil.copy(recorded[0], tmp_path / "robot.h5")
    before = Path(ds_path).read_bytes()
    lab = write_labels(tmp_path / "new.json", {"a": {"first_success": None},
                                               "b": {"labels": [1, 0] * (N // 2)}})
    assert main(["demos", "relabel", str(ds_path), str(lab)]) == 0
    assert Path(ds_path).read_bytes() == before  # the input is never replaced by default
    new = load_dataset(tmp_path / "robot-relabelled.h5")
    old = load_dataset(ds_path)
    assert not new.episodes[0].success.any()
    np.testing.assert_array_equal(new.episodes[1].success, np.arange(N) % 2 == 0)
    for a, b in zip(old.episodes, new.episodes, strict=True):
        np.testing.assert_array_equal(a.frames, b.frames)
        np.testing.assert_array_equal(a.progress, b.progress)
    assert new.config["labels"]["file"] == "new.json"
    # an explicit --out naming the input replaces it (atomically)
    assert main(["demos", "relabel", str(ds_path), str(lab), "--out", str(ds_path)]) == 0
    assert not load_dataset(ds_path).episodes[0].success.any()
    # labels that do not fit the dataset are refused, naming the file and episode
    bad = write_labels(tmp_path / "bad.json", {"a": {"first_success": 99},
                                               "b": {"first_success": 1}})
    capsys.readouterr()
    assert main(["demos", "relabel", str(ds_path), str(bad), "--out",
                 str(tmp_path / "bad.h5")]) == 2
    err = capsys.readouterr().err
    assert "bad.json: episode 'a'" in err and "first_success 99 is past the last frame" in err
    assert not (tmp_path / "bad.h5").exists()


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    try:
        from playwright.sync_api import sync_playwright
    except ImportError as exc:
        pytest.skip(f"playwright is not installed: {exc}")
    pw = sync_playwright().start()
    try:
        b = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
    except Exception as exc:  # no browser: skipped with the reason, never faked
        pw.stop()
        pytest.skip(f"cannot launch {CHROMIUM}: {exc}")
    yield b
    b.close()
    pw.stop()


def test_label_page_in_browser(browser: Any, recorded: tuple[Path, Path], classifier: Path,
                               tmp_path: Path) -> None:
    ds_path, src = recorded
    page_path = tmp_path / "labels.html"
    assert main(["demos", "label", str(ds_path), "--classifier", str(classifier),
                 "--out", str(page_path)]) == 0
    suggested = _page_data(page_path.read_text())["episodes"][0]["suggested"]
    ctx = browser.new_context(viewport={"width": 1200, "height": 860}, accept_downloads=True)
    page = ctx.new_page()
    requests: list[str] = []
    page.on("request", lambda r: requests.append(r.url))
    page.goto(page_path.as_uri())
    # opens with the classifier's suggestion selected and P drawn under the strip
    assert page.locator("#slider").input_value() == str(suggested or 0)
    assert len(page.locator("#prob").get_attribute("points").split()) == N
    assert page.locator("#strip .cell").count() == N
    shot = tmp_path / "label_page.png"
    page.screenshot(path=str(shot), full_page=True)
    assert shot.stat().st_size > 10_000
    if os.environ.get("VISREWARD_LABEL_SCREENSHOT"):
        keep = Path(os.environ["VISREWARD_LABEL_SCREENSHOT"])
        keep.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(shot, keep)

    # episode a: scrub with the slider and the arrow keys, mark frame 5 as the first success
    page.locator("#slider").fill("8")
    assert "frame 8 of 11" in page.locator("#frameinfo").inner_text()
    page.keyboard.press("ArrowLeft")
    page.keyboard.press("ArrowLeft")
    page.keyboard.press("ArrowLeft")
    assert "frame 5 of 11" in page.locator("#frameinfo").inner_text()
    page.locator("#big").click()  # focus off the slider: the keys are the page's
    page.keyboard.press("s")
    assert page.locator("#state").inner_text() == "SUCCESS"
    assert page.locator("#strip .cell.success").count() == N - 5
    # episode b: never succeeds, except frames 2 and 3 toggled by hand
    page.keyboard.press("]")
    assert "episode b" in page.locator("#frameinfo").inner_text()
    page.click("#never")
    for t in (2, 3):
        page.click(f'#strip .cell[data-frame="{t}"]')
        page.keyboard.press("t")
    with page.expect_download() as info:
        page.click("#save")
    download = info.value
    assert download.suggested_filename == "robot-labels.json"
    saved = tmp_path / download.suggested_filename
    download.save_as(saved)
    ctx.close()
    assert all(u.startswith(("file:", "data:", "blob:")) for u in requests), requests
    b_labels = [int(t in (2, 3)) for t in range(N)]
    assert json.loads(saved.read_text()) == {
        "format": "visreward-labels", "version": 1,
        "episodes": {"a": {"first_success": 5}, "b": {"labels": b_labels}}}

    # the saved file is what `demos relabel` and `demos import --labels` read
    out = tmp_path / "relabelled.h5"
    assert main(["demos", "relabel", str(ds_path), str(saved), "--out", str(out)]) == 0
    again = tmp_path / "again.h5"
    assert main(["demos", "import", str(src), "--task", "my-robot", "--labels", str(saved),
                 "--out", str(again)]) == 0
    for path in (out, again):
        a, b = load_dataset(path).episodes
        np.testing.assert_array_equal(a.success, np.arange(N) >= 5)
        np.testing.assert_array_equal(b.success, np.asarray(b_labels, dtype=bool))
        np.testing.assert_allclose(b.progress, np.arange(N) / (N - 1), rtol=1e-6)


def test_label_page_without_classifier(browser: Any, recorded: tuple[Path, Path],
                                       tmp_path: Path) -> None:
    page_path = tmp_path / "plain.html"
    assert main(["demos", "label", str(recorded[0]), "--out", str(page_path)]) == 0
    page = browser.new_page()
    page.goto(page_path.as_uri())
    # the dataset's own labels; no plot, no suggestion to take
    assert page.locator("#summary").inner_text() == f"Labels: first success at frame {A_FIRST}"
    assert page.locator("#suggest").is_disabled()
    assert page.locator("#prob").count() == 0
    page.close()
