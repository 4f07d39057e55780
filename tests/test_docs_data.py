"""docs/data and docs/figures keep only what the docs cite: every file there is named in README.md
or a docs/*.md page, by its own path or by its folder's (nothing is imported)."""

from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
KEPT = ("data", "figures")  # docs/ subfolders whose files must be cited


def uncited(root: Path) -> list[str]:
    """Files under root/docs/{data,figures} that no page names, as paths from root."""
    pages = [root / "README.md", *sorted((root / "docs").glob("*.md"))]
    text = "\n".join(p.read_text() for p in pages if p.is_file())
    docs = root / "docs"
    missing = []
    for kept in KEPT:
        for path in sorted((docs / kept).rglob("*")):
            if not path.is_file():
                continue
            names = {str(path.relative_to(docs))}
            if path.parent != docs / kept:  # a file in a folder of its own may be cited by it
                names.add(str(path.parent.relative_to(docs)))
            if not any(name in text for name in names):
                missing.append(str(path.relative_to(root)))
    return missing


def test_every_kept_file_is_cited():
    assert uncited(ROOT) == []


def test_an_uncited_file_is_seen(tmp_path):
    (tmp_path / "docs" / "data" / "cited").mkdir(parents=True)
    (tmp_path / "docs" / "figures").mkdir()
    (tmp_path / "docs" / "data" / "cited" / "a.json").write_text("{}")
    (tmp_path / "docs" / "figures" / "lost.png").write_bytes(b"")
    (tmp_path / "README.md").write_text("curves in docs/data/cited/; figures below")
    assert uncited(tmp_path) == ["docs/figures/lost.png"]
