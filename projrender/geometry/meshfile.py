"""Mesh files: any format trimesh reads (OBJ, PLY, STL, glTF/GLB scenes
flattened with their node transforms), read unprocessed so that bad
geometry can be reported, and every failure a SceneError naming the file."""

from __future__ import annotations

from pathlib import Path

import numpy as np


class SceneError(ValueError):
    """A mesh file that cannot be read (bad input: the CLI exits with status 2)."""


#: Longest path quoted in a message (a typo can be kilobytes long).
MAX_QUOTED_PATH = 120


def _quoted_path(path: Path) -> str:
    text, half = str(path), MAX_QUOTED_PATH // 2
    return text if len(text) <= MAX_QUOTED_PATH else f"{text[:half]}...{text[-half:]}"


def mesh_file_problem(path: Path) -> str | None:
    """Why the mesh file ``path`` cannot be opened ("file not found: PATH",
    "cannot read PATH: File name too long", ...), or None if it is a file."""
    try:
        if Path(path).is_file():
            return None
    except OSError as exc:  # e.g. ENAMETOOLONG, EACCES: is_file only swallows "missing"
        return f"cannot read {_quoted_path(path)}: {exc.strerror or exc}"
    return f"file not found: {_quoted_path(path)}"


def _read_obj_faces(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and faces of an OBJ file with the indices as written (0-based,
    negative ones resolved, polygons fanned into triangles), for files that
    trimesh's loader refuses because a face index is out of range: the bad
    faces are then dropped and counted by clean_triangles. Returns
    (vertices (v, 3) float64, faces (f, 3) int64)."""
    vertices, faces = [], []
    with open(path, encoding="utf-8", errors="replace") as fh:
        for line in fh:
            parts = line.split()
            if not parts:
                continue
            if parts[0] == "v" and len(parts) >= 4:
                vertices.append([float(x) for x in parts[1:4]])
            elif parts[0] == "f" and len(parts) >= 4:
                idx = [int(p.split("/")[0]) for p in parts[1:]]
                idx = [i - 1 if i > 0 else len(vertices) + i for i in idx]  # 1-based, or relative if < 0
                faces.extend([idx[0], idx[k], idx[k + 1]] for k in range(1, len(idx) - 1))
    return np.asarray(vertices, np.float64).reshape(-1, 3), np.asarray(faces, np.int64).reshape(-1, 3)


def load_mesh_file(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Any format trimesh reads (OBJ, PLY, STL, glTF/GLB, ...), scenes flattened
    with their node transforms. Returns (vertices (v, 3) float64, faces (f, 3)
    int64), unprocessed so that bad geometry can be reported. Every failure
    is a SceneError naming the file."""
    problem = mesh_file_problem(path)
    if problem is not None:
        raise SceneError(problem)
    import trimesh  # here, not at the top: a scene of analytic shapes never needs it (80 ms of imports)

    try:
        loaded = trimesh.load_scene(str(path), process=False)
        mesh = loaded.to_mesh()
    except OSError as exc:
        raise SceneError(f"cannot read {path}: {exc.strerror or exc}") from None
    except IndexError as exc:
        if path.suffix.lower() != ".obj":
            raise SceneError(f"{path}: cannot read mesh (a face index is out of range: {exc})") from None
        try:  # trimesh's OBJ loader fails on a face index out of range: read the faces as written
            return _read_obj_faces(path)
        except (OSError, ValueError) as exc2:
            raise SceneError(f"{path}: cannot read mesh ({type(exc2).__name__}: {exc2})") from None
    except (ModuleNotFoundError, UnicodeDecodeError):
        # trimesh guesses the encoding of undecodable text with an optional module
        raise SceneError(f"{path}: cannot read mesh (not valid {path.suffix or 'mesh'} data)") from None
    except Exception as exc:  # trimesh raises many types for unreadable files
        raise SceneError(f"{path}: cannot read mesh ({type(exc).__name__}: {exc})") from None
    vertices = np.asarray(mesh.vertices, dtype=np.float64).reshape(-1, 3)
    faces = np.asarray(mesh.faces, dtype=np.int64).reshape(-1, 3)
    return vertices, faces
