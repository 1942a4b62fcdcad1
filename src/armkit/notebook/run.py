"""Execute notebooks on a real Jupyter kernel: ``python -m armkit.notebook.run SRC OUT``.

Each ``*.ipynb`` of the folder ``SRC`` runs top to bottom with nbclient on the
``python3`` kernel (ipykernel, the same interpreter); the executed copy is written to
``OUT``. The first cell that raises stops the run with its notebook, cell and error on
one line and exit status 1. Used by ``make notebooks``.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path


def run(source: Path, target: Path) -> int:
    """Execute every notebook of ``source`` into ``target``; return the exit status."""
    try:
        import nbclient
        import nbformat
    except ImportError:
        print("error: nbclient and nbformat are needed (make install adds them)",
              file=sys.stderr)
        return 2
    paths = sorted(source.glob("*.ipynb"))
    if not paths:
        print(f"error: no notebooks in {source}", file=sys.stderr)
        return 2
    target.mkdir(parents=True, exist_ok=True)
    for path in paths:
        start = time.perf_counter()
        notebook = nbformat.read(path, as_version=4)
        client = nbclient.NotebookClient(notebook, timeout=900, kernel_name="python3",
                                         resources={"metadata": {"path": str(target)}})
        try:
            client.execute()
        except nbclient.exceptions.CellExecutionError as exc:
            last = str(exc).strip().splitlines()[-1] if str(exc).strip() else type(exc).__name__
            print(f"error: {path.name}: {last}", file=sys.stderr)
            return 1
        finally:
            nbformat.write(notebook, target / path.name)
        print(f"{path.name}: ran in {time.perf_counter() - start:.1f} s")
    return 0


def main(argv: list[str] | None = None) -> int:
    """Command-line entry: ``SRC OUT``."""
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 2:
        print("usage: python -m armkit.notebook.run SRC_FOLDER OUT_FOLDER", file=sys.stderr)
        return 2
    return run(Path(args[0]), Path(args[1]))


if __name__ == "__main__":
    sys.exit(main())
