"""A small data set of morphs: random bumpy spheres interpolated from one template by three methods, saved as one
NPY array per method, with a figure of a few frames of each.

    python3 python/examples/morph_dataset.py [OUTPUT_FOLDER]

Every array is (samples * frames, V, 3) float32: what a shape-space model trains on. The figure (morphs.png) shows
frames 0, 3 and 7 of the first sample, seen from the side.
"""
import os
import sys

import matplotlib

matplotlib.use("Agg")  # files only: no display needed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import morphcl  # noqa: E402


def main(folder):
    os.makedirs(folder, exist_ok=True)
    template, faces = morphcl.icosphere(3)
    samples, frames = 4, 8
    rng = np.random.default_rng(2026)
    data = {"linear": [], "affine": [], "arap": []}
    for s in range(samples):
        target, _ = morphcl.bumpy_sphere(3, angle=rng.uniform(0.3, 1.5))
        target = target * rng.uniform(0.8, 1.2, size=3)
        data["linear"].append(morphcl.linear([template, target], frames))
        data["affine"].append(morphcl.affine(template, target, frames))
        data["arap"].append(morphcl.arap(template, target, faces, frames))
    for method, runs in data.items():
        array = np.concatenate(runs)
        np.save(os.path.join(folder, f"{method}.npy"), array)
        print(f"{method}: {array.shape} {array.dtype} -> {os.path.join(folder, method + '.npy')}")

    shown = [0, 3, 7]
    figure, axes = plt.subplots(len(data), len(shown), figsize=(3 * len(shown), 3 * len(data)))
    for row, (method, runs) in enumerate(data.items()):
        for col, k in enumerate(shown):
            ax = axes[row][col]
            v = runs[0][k]
            ax.triplot(v[:, 0], v[:, 2], faces, linewidth=0.3, color="k")
            ax.set_aspect("equal")
            ax.set_axis_off()
            ax.set_title(f"{method}, frame {k}", fontsize=9)
    path = os.path.join(folder, "morphs.png")
    figure.savefig(path, dpi=100, bbox_inches="tight")
    print(f"figure -> {path}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "morph-dataset")
