"""Write sweep.ipynb from sweep.py: one notebook cell per `# %%` block (`# %% [markdown]` blocks
become markdown cells without their leading '# '). Usage: python3 make_notebook.py"""
import json
import os

HERE = os.path.dirname(os.path.abspath(__file__))


def cells(source):
    """The (kind, lines) blocks of a script with `# %%` markers."""
    out = []
    for line in source.splitlines():
        if line.startswith("# %%"):
            out.append(("markdown" if "[markdown]" in line else "code", []))
        elif out:
            out[-1][1].append(line)
    for kind, lines in out:
        while lines and not lines[-1].strip():
            lines.pop()
        if kind == "markdown":
            lines[:] = [l[2:] if l.startswith("# ") else l.lstrip("#") for l in lines]
    return out


def notebook(source):
    nb_cells = []
    for kind, lines in cells(source):
        text = [l + "\n" for l in lines[:-1]] + lines[-1:]
        cell = {"cell_type": kind, "metadata": {}, "source": text}
        if kind == "code":
            cell.update(execution_count=None, outputs=[])
        nb_cells.append(cell)
    return {"cells": nb_cells, "metadata": {"kernelspec": {"display_name": "Python 3", "language": "python",
                                                           "name": "python3"},
                                            "language_info": {"name": "python"}},
            "nbformat": 4, "nbformat_minor": 5}


if __name__ == "__main__":
    src = open(os.path.join(HERE, "sweep.py")).read()
    with open(os.path.join(HERE, "sweep.ipynb"), "w") as f:
        json.dump(notebook(src), f, indent=1)
        f.write("\n")
