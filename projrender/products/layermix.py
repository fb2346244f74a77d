"""Every combination of hidden layers, exactly, from a few renders per frame.

The explorer shows frame K with any set H of its layers switched off. Where
the text goes does not depend on which layers are shown
(``OverlayConfig.for_layout``), so a layer changes only the pixels it draws
on: pixel p depends on H only through H ∩ G_p, where G_p, the layers that
*touch* p, are those whose ink is there. The value of p with H off is then
that of any render whose hidden set meets G_p in the same layers.

A layer's ink is found by comparing renders that differ in that layer
alone: the frame and the frame without it, the render with every layer off
and the one with only that layer drawn, and for a layer whose ink can be
the background's own colour (the image plane shows the primary's picture,
background included) the renders with it and one other layer drawn
against that other layer alone (``PAIRED``). ``needed`` then names the hidden
sets no render covers yet for some pixel's touching layers; once they are
rendered every pixel of every combination has a source.

The page draws the frame and over it each hidden layer's patch (the render
without that layer, where it differs from the frame: right wherever one
hidden layer touches a pixel), then, where two or more hidden layers touch
pixels of a tile, that tile's *fix* for the hidden set: a TILE x TILE cell
of the right pixels, stored in one atlas image per frame (``fixes``). A fix
is kept only where the patches alone would be wrong.

Layers are bits: layer i of the explorer's list is bit i; a render is keyed
by the mask of the layers it has off.
"""

from __future__ import annotations

from itertools import combinations

import numpy as np

#: Side (px) of the tiles the fixes replace; cells per row of the atlas.
TILE = 8
ATLAS_COLUMNS = 64
#: Layers whose ink can equal what is under it without them (the image
#: plane's texture is the primary's picture: the background where it sees
#: none), so that renders differing in them alone can be equal: each is
#: also drawn with every other layer to find where it lies over that one.
PAIRED = ("image_plane",)


def differs(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(H, W) bool: where two (H, W, C) images differ."""
    return np.any(a != b, axis=-1)


def _alone(i: int, n: int, parents: dict[int, int]) -> tuple[int, int]:
    """The hidden sets of layer i drawn alone and of what it is drawn over
    then: none, or its parent (a layer drawn only with another one)."""
    everything = (1 << n) - 1
    under = everything & ~(1 << parents[i]) if i in parents else everything
    return under & ~(1 << i), under


def first_renders(n: int, paired: list[int], parents: dict[int, int]) -> list[int]:
    """The hidden sets every frame is rendered with (besides the frame, 0):
    all off, each layer off, each layer alone (with its parent, if it is
    drawn only with another one: ``parents``, layer -> layer), and each
    ``paired`` layer with each other one."""
    everything = (1 << n) - 1
    masks = [everything] + [1 << i for i in range(n)]
    masks += [m for i in range(n) for m in _alone(i, n, parents)]
    masks += [_alone(i, n, parents)[0] & ~(1 << p) for p in paired for i in range(n) if i != p]
    return list(dict.fromkeys(masks))


def touching(renders: dict[int, np.ndarray], n: int, paired: list[int], parents: dict[int, int]) -> np.ndarray:
    """(H, W) int64: per pixel the mask of the layers whose ink is there,
    from pairs of ``renders`` (hidden mask -> image) that differ in one layer."""
    everything = (1 << n) - 1
    g = np.zeros(renders[0].shape[:2], np.int64)
    for i in range(n):
        bit = 1 << i
        alone, under = _alone(i, n, parents)
        ink = differs(renders[0], renders[bit]) | differs(renders[alone], renders[under])
        if i in paired:  # over each other layer drawn alone
            for j in range(n):
                if j != i:
                    other = _alone(j, n, parents)[0]
                    ink |= differs(renders[other & ~bit], renders[other])
        g |= ink.astype(np.int64) << i
    for child, parent in parents.items():  # the parent's absence takes the child's ink too
        g |= ((g >> child) & 1) << parent
    return g


def _cover(masks, hidden: int, group: int) -> int | None:
    """A render (its mask) meeting ``group`` in exactly ``hidden``, the first of ``masks``, or None."""
    return next((m for m in masks if m & group == hidden), None)


def needed(renders: dict[int, np.ndarray], g: np.ndarray) -> list[int]:
    """The hidden sets to render so that every subset of every pixel's
    touching layers has a render meeting them in it."""
    masks, more = list(renders), []
    for group in np.unique(g).tolist():
        bits = [i for i in range(group.bit_length()) if group >> i & 1]
        for k in range(len(bits) + 1):
            for subset in combinations(bits, k):
                hidden = sum(1 << i for i in subset)
                if _cover(masks + more, hidden, group) is None:
                    more.append(hidden)
    return more


def _gather(masks: list[int], flat: np.ndarray, hidden: np.ndarray, g: np.ndarray) -> np.ndarray:
    """Per pixel of ``g`` (h, w), its value in a render meeting its touching
    layers in ``hidden`` (h, w): ``flat`` (renders, h * w, C) holds the
    renders of ``masks`` over those pixels."""
    keys, inverse = np.unique(np.stack([hidden.ravel(), g.ravel()]), axis=1, return_inverse=True)
    pick = np.array([masks.index(_cover(masks, int(h), int(grp))) for h, grp in keys.T], np.int64)
    rows = pick[inverse.ravel()]
    return flat[rows, np.arange(rows.size)].reshape(hidden.shape + flat.shape[-1:])


def patched(renders: dict[int, np.ndarray], hidden: int, n: int, sl=np.s_[:, :]) -> np.ndarray:
    """What the page shows from the patches alone with ``hidden`` off, of
    ``sl``: the frame, and over it each hidden layer's render where it
    differs from the frame, the first layers on top (the page's order)."""
    full = renders[0][sl]
    out = full.copy()
    for i in reversed(range(n)):
        if hidden >> i & 1:
            single = renders[1 << i][sl]
            mask = differs(single, full)
            out[mask] = single[mask]
    return out


def fixes(renders: dict[int, np.ndarray], g: np.ndarray, n: int) -> tuple[np.ndarray | None, list[list]]:
    """The tiles where the patches alone are wrong for some hidden set, and
    their right pixels: (atlas (rows * TILE, ATLAS_COLUMNS * TILE, C) or None,
    tiles), each tile [x, y, w, h, G, S1, cell1, S2, cell2, ...]: its
    touching layers G and, per hidden set S (S ⊆ G, two or more layers)
    that needs it, the atlas cell to draw; identical cells are stored once."""
    height, width = g.shape
    multi = (g & (g - 1)) != 0  # pixels two or more layers touch
    masks = list(renders)
    tiles_y, tiles_x = np.nonzero(np.add.reduceat(np.add.reduceat(multi.astype(np.int64), np.arange(0, height, TILE),
                                                                  0), np.arange(0, width, TILE), 1))
    cells, seen, tiles = [], {}, []
    for y0, x0 in zip((tiles_y * TILE).tolist(), (tiles_x * TILE).tolist()):
        sl = np.s_[y0:min(y0 + TILE, height), x0:min(x0 + TILE, width)]
        gt = g[sl]
        flat = np.stack([renders[m][sl] for m in masks]).reshape(len(masks), gt.size, -1)
        group = int(np.bitwise_or.reduce(gt.ravel()))
        bits = [i for i in range(group.bit_length()) if group >> i & 1]
        entry = [x0, y0, gt.shape[1], gt.shape[0], group]
        for k in range(2, len(bits) + 1):
            for subset in combinations(bits, k):
                hidden = sum(1 << i for i in subset)
                right = _gather(masks, flat, gt & hidden, gt)
                if np.array_equal(right, patched(renders, hidden, n, sl)):
                    continue
                key = right.tobytes() + bytes(right.shape[:2])
                if key not in seen:
                    seen[key] = len(cells)
                    cells.append(right)
                entry += [hidden, seen[key]]
        if len(entry) > 5:
            tiles.append(entry)
    if not cells:
        return None, []
    rows = -(-len(cells) // ATLAS_COLUMNS)
    atlas = np.zeros((rows * TILE, ATLAS_COLUMNS * TILE, renders[0].shape[-1]), renders[0].dtype)
    for c, cell in enumerate(cells):
        y, x = divmod(c, ATLAS_COLUMNS)
        atlas[y * TILE:y * TILE + cell.shape[0], x * TILE:x * TILE + cell.shape[1]] = cell
    return atlas, tiles
