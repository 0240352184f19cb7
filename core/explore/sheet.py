"""The contact sheet: the best designs' exploded views in a grid, each captioned with its metrics."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from core.explore.ranking import describe

COLUMNS = 4
CAPTION_PX = 84  # caption height under each picture
FONT_PX = 15


def _caption(row: dict[str, Any], rank: int, front: int, objectives: list[str]) -> list[str]:
    def fmt(v):
        return "-" if v is None else (f"{v:.4g}" if isinstance(v, float) else str(v))

    where = "Pareto set" if front == 1 else f"front {front}"
    lines = [
        f"#{rank} {row['id'][:8]} ({where})  K={row['parts']}  seed {row['seed']}  teeth {row['max_faces']}",
        f"{row['source']}",
        describe(row, objectives, sep="  "),
    ]
    extra = [(k, row.get(k)) for k in ("thin_parts", "setups", "mu_star") if row.get(k) is not None]
    if extra:
        lines.append("  ".join(f"{k} {fmt(v)}" for k, v in extra))
    return lines


def contact_sheet(pictures: list[tuple[dict[str, Any], int, Path]], objectives: list[str], path: Path) -> Path:
    """Compose (row, Pareto front number, exploded PNG), best first, into one PNG at `path`; returns it."""
    from PIL import Image, ImageDraw, ImageFont

    images = [Image.open(p).convert("RGB") for _, _, p in pictures]
    w = max(im.width for im in images)
    h = max(im.height for im in images)
    cols = max(2, min(COLUMNS, len(images)))
    rows = -(-len(images) // cols)
    title_px = 36
    sheet = Image.new("RGB", (cols * w, title_px + rows * (h + CAPTION_PX)), "white")
    draw = ImageDraw.Draw(sheet)
    font = ImageFont.load_default(size=FONT_PX)
    draw.text(
        (10, 8),
        f"best {len(images)} designs by {', '.join(objectives)}",
        fill="black",
        font=ImageFont.load_default(size=20),
    )
    for n, ((row, front, _), im) in enumerate(zip(pictures, images)):
        x, y = (n % cols) * w, title_px + (n // cols) * (h + CAPTION_PX)
        sheet.paste(im, (x, y))
        draw.rectangle([x, y, x + w - 1, y + h + CAPTION_PX - 1], outline=(180, 180, 180))
        for k, text in enumerate(_caption(row, n + 1, front, objectives)):
            draw.text((x + 8, y + h + 4 + k * (FONT_PX + 4)), text, fill="black", font=font)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp.png")
    sheet.save(tmp)
    tmp.replace(path)
    return path
