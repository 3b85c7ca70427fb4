"""The hand-written metadata example of docs/policy.md, read from the page itself."""
from pathlib import Path

MARKER = "<!-- hand-written-metadata-example -->"
_text = (Path(__file__).resolve().parents[2] / "docs" / "policy.md").read_text()
HAND_WRITTEN_METADATA = _text.split(MARKER, 1)[1].split("```json", 1)[1].split("```", 1)[0]
