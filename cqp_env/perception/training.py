"""Training the image-side classifiers on labelled frames: pLDA on superpixel majority labels and the
foreground FCN on downscaled label images, with per-frame sample caches and per-epoch checkpoints
(both written atomically) so that interrupted training resumes where it stopped.
"""
from __future__ import annotations

import hashlib
import json
import warnings
from pathlib import Path

import cv2
import numpy as np
import torch
from torch.nn import functional as F
from tqdm import tqdm

from cqp_env.core.classes import N_CLASSES, PEDESTRIAN, UNLABELLED, VEHICLE
from cqp_env.perception.fcn import N_OUTPUTS, OUTPUT_CLASSES, ForegroundFCN, downscale, image_tensor
from cqp_env.perception.features import N_FEATURES, superpixel_features
from cqp_env.perception.plda import PLDA
from cqp_env.perception.superpixels import slic_superpixels, superpixel_centroids, superpixel_majority, superpixel_sizes
from cqp_env.core.storage import load_npz, save_npz

IGNORE = 255  # FCN target of unlabelled pixels


class FrameSelection:
    """Every `every`-th frame of each source, in order, with a length (so progress bars show an ETA)."""

    def __init__(self, sources, every=1):
        if every < 1:
            raise ValueError(f"every must be ≥ 1, got {every}")
        self.items = [(source, i) for source in sources for i in range(0, len(source), every)]

    def __len__(self):
        return len(self.items)

    def __iter__(self):
        return (source.frame(i) for source, i in self.items)


def _frame_labels(frame, where):
    if frame.labels is None:
        raise ValueError(f"{where}: frame {frame.drive}#{frame.index} has no ground-truth label image (Frame.labels)")
    labels = np.asarray(frame.labels)
    bad = (labels != UNLABELLED) & (labels >= N_CLASSES)
    if bad.any():
        raise ValueError(f"{where}: frame {frame.drive}#{frame.index} labels hold ids {np.unique(labels[bad])[:5].tolist()} "
                         f"outside 0..{N_CLASSES - 1} and {UNLABELLED}")
    return labels


# ---------------------------------------------------------------------------------------------- pLDA
def labelled_superpixels(frame, n_segments=1600):
    """Features (m×506), majority ground-truth class (−1 none), its share and the size of every superpixel
    of one labelled frame."""
    labels = _frame_labels(frame, "labelled_superpixels")
    superpixels, m = slic_superpixels(frame.image, n_segments=n_segments)
    centroids, size = superpixel_centroids(superpixels, m), superpixel_sizes(superpixels, m)
    features = superpixel_features(frame.image, superpixels, m, centroids, size)
    majority, share = superpixel_majority(labels, superpixels, m, N_CLASSES, ignore=UNLABELLED)
    return features, majority, share, size


def plda_samples(frame, n_segments=1600, min_share=0.5):
    """Features (n×506) and majority labels (n,) of the superpixels of one labelled frame whose
    majority class covers at least `min_share` of their pixels."""
    features, majority, share, _ = labelled_superpixels(frame, n_segments)
    keep = (majority >= 0) & (share >= min_share)
    return features[keep], majority[keep]


def _keyed_frames(frames):
    """(identity, frame getter) pairs: a FrameSelection names frames by source identity and index without
    rendering them; other iterables of Frames by drive, index and a digest of the image."""
    if isinstance(frames, FrameSelection):
        for source, i in frames.items:
            yield f"{source.identity}#{i}", (lambda source=source, i=i: source.frame(i))
        return
    for frame in frames:
        digest = hashlib.sha256(np.ascontiguousarray(frame.image[::8, ::8]).tobytes()).hexdigest()[:16]
        yield f"{frame.drive}#{frame.index}#{digest}", (lambda frame=frame: frame)


def per_frame_cached(frames, compute, kind, settings, cache_dir=None, progress=True):
    """Yield compute(frame) (a dict of arrays) for each frame; with cache_dir each result is kept in
    `kind-<hash>.npz` (keyed by the frame's identity and settings), so a re-run reads instead of recomputing."""
    total = len(frames) if hasattr(frames, "__len__") else None
    for identity, get_frame in tqdm(_keyed_frames(frames), total=total, desc=kind, unit="frame", disable=not progress):
        key = hashlib.sha256(json.dumps({"frame": identity, **settings}, sort_keys=True).encode()).hexdigest()[:20]
        path = Path(cache_dir) / f"{kind}-{key}.npz" if cache_dir else None
        if path is not None and path.is_file():
            yield load_npz(path, f"{kind} cache")
            continue
        result = compute(get_frame())
        if path is not None:
            save_npz(path, result)
        yield result


def collect_plda_samples(frames, cache_dir=None, n_segments=1600, min_share=0.5, progress=True):
    """Stack plda_samples over frames (cached per frame in cache_dir when given)."""
    settings = {"n_segments": n_segments, "min_share": min_share, "n_features": N_FEATURES}

    def compute(frame):
        X, y = plda_samples(frame, n_segments=n_segments, min_share=min_share)
        return {"features": X, "labels": y}

    results = list(per_frame_cached(frames, compute, "plda-samples", settings, cache_dir, progress))
    if not results:
        raise ValueError("collect_plda_samples: no frames given")
    return np.vstack([r["features"] for r in results]), np.concatenate([r["labels"] for r in results])


def train_plda(frames, cache_dir=None, n_segments=1600, min_share=0.5, solver="lsqr", shrinkage="auto", progress=True):
    """Fit a PLDA on the superpixels of labelled frames; returns (model, training accuracy, samples)."""
    X, y = collect_plda_samples(frames, cache_dir, n_segments, min_share, progress)
    model = PLDA(solver=solver, shrinkage=shrinkage).fit(X, y)
    return model, float(np.mean(model.predict(X) == y)), len(y)


# ----------------------------------------------------------------------------------------------- FCN
def fcn_targets(labels):
    """Class image -> FCN target: 0 background, 1 pedestrian/cyclist, 2 vehicle, IGNORE unlabelled."""
    target = np.zeros(labels.shape, np.uint8)
    target[labels == PEDESTRIAN] = 1
    target[labels == VEHICLE] = 2
    target[labels == UNLABELLED] = IGNORE
    return target


def fcn_training_data(frames, scale=0.5, cache_dir=None, progress=True):
    """Downscaled images (B×h×w×3 uint8) and targets (B×h×w uint8) of labelled frames (cached per frame in
    cache_dir when given). Frames of several sizes (KITTI odometry's 1241×376 and 1226×370) are cropped to the
    smallest from their top left: training takes random crops of them anyway."""

    def compute(frame):
        labels = _frame_labels(frame, "fcn_training_data")
        small = downscale(frame.image, scale)
        target = fcn_targets(cv2.resize(labels, small.shape[1::-1], interpolation=cv2.INTER_NEAREST))
        return {"image": small, "target": target}

    results = list(per_frame_cached(frames, compute, "fcn-data", {"scale": scale}, cache_dir, progress))
    if not results:
        raise ValueError("fcn_training_data: no frames given")
    height, width = (min(r["image"].shape[axis] for r in results) for axis in (0, 1))
    return (np.stack([r["image"][:height, :width] for r in results]),
            np.stack([r["target"][:height, :width] for r in results]))


def class_weights(targets, power=0.25):
    """Weights frequency^−power of the 3 FCN classes (mean 1): rare foreground counts more, mildly,
    since stronger weighting trades precision for recall."""
    counts = np.bincount(targets[targets != IGNORE].ravel(), minlength=N_OUTPUTS).astype(np.float64)
    weights = np.maximum(counts, 1.0) ** -power
    return weights / weights.mean()


def _random_crops(images, targets, index, crop, rng):
    height, width = images.shape[1:3]
    ch, cw = min(crop[0], height), min(crop[1], width)
    top = rng.integers(0, height - ch + 1, len(index))
    left = rng.integers(0, width - cw + 1, len(index))
    flip = rng.random(len(index)) < 0.5
    rows = top[:, None] + np.arange(ch)[None, :]
    cols = left[:, None] + np.arange(cw)[None, :]
    cols = np.where(flip[:, None], cols[:, ::-1], cols)
    batch_images = images[index[:, None, None], rows[:, :, None], cols[:, None, :]]
    batch_targets = targets[index[:, None, None], rows[:, :, None], cols[:, None, :]]
    return batch_images, batch_targets


def _checkpoint_state(model, optimizer, epoch, settings):
    arrays = {f"state/{k}": v.detach().cpu().numpy() for k, v in model.net.state_dict().items()}
    for index, state in optimizer.state_dict()["state"].items():
        for name, value in state.items():
            arrays[f"opt/{index}/{name}"] = torch.as_tensor(value).detach().cpu().numpy()
    arrays["epoch"] = np.array(epoch)
    arrays["settings"] = np.array(json.dumps(settings, sort_keys=True))
    return arrays


def _restore_checkpoint(path, model, optimizer, settings):
    data = load_npz(path, "FCN checkpoint", ("settings", "epoch"))
    if str(data["settings"]) != json.dumps(settings, sort_keys=True):
        raise ValueError(f"{path}: checkpoint was written with other settings ({data['settings']}); "
                         "delete it or use another --out")
    model.net.load_state_dict({k[6:]: torch.from_numpy(v) for k, v in data.items() if k.startswith("state/")})
    restored = {}
    for key, value in data.items():
        if key.startswith("opt/"):
            _, index, name = key.split("/")
            restored.setdefault(int(index), {})[name] = torch.from_numpy(value)
    state = optimizer.state_dict()
    state["state"] = restored
    optimizer.load_state_dict(state)
    return int(data["epoch"])


def train_fcn(images, targets, epochs=30, batch_size=8, crop=(160, 320), lr=3e-3, scale=0.5, width=16, seed=0,
              checkpoint=None, progress=True):
    """Train a ForegroundFCN with Adam and class-weighted cross-entropy on random flipped crops.

    images/targets come from fcn_training_data at the same `scale`. With `checkpoint` (a .npz path)
    the state is saved after every epoch and training resumes from it.
    """
    if epochs < 1 or batch_size < 1:
        raise ValueError(f"epochs and batch_size must be ≥ 1, got {epochs} and {batch_size}")
    settings = {"epochs": epochs, "batch_size": batch_size, "crop": list(crop), "lr": lr, "scale": scale,
                "width": width, "seed": seed, "n_images": len(images), "shape": list(images.shape[1:3])}
    model = ForegroundFCN(scale=scale, width=width, seed=seed)
    optimizer = torch.optim.Adam(model.net.parameters(), lr=lr)
    scheduler_steps = epochs * int(np.ceil(len(images) / batch_size))
    scheduler = torch.optim.lr_scheduler.OneCycleLR(optimizer, max_lr=lr, total_steps=scheduler_steps)
    start = 0
    if checkpoint is not None and Path(checkpoint).is_file():
        start = _restore_checkpoint(checkpoint, model, optimizer, settings)
        with warnings.catch_warnings():  # replaying the schedule without optimizer steps is intended
            warnings.simplefilter("ignore", UserWarning)
            for _ in range(start * int(np.ceil(len(images) / batch_size))):
                scheduler.step()
    weight = torch.tensor(class_weights(targets), dtype=torch.float32)
    model.net.train()
    bar = tqdm(total=scheduler_steps, initial=start * int(np.ceil(len(images) / batch_size)), desc="FCN training",
               unit="batch", disable=not progress)
    for epoch in range(start, epochs):
        rng = np.random.default_rng([seed, epoch])  # per-epoch stream: a resumed run replays the same crops
        order = rng.permutation(len(images))
        for first in range(0, len(order), batch_size):
            batch_images, batch_targets = _random_crops(images, targets, order[first:first + batch_size], crop, rng)
            logits = model.net(image_tensor(batch_images))
            loss = F.cross_entropy(logits, torch.from_numpy(batch_targets.astype(np.int64)), weight=weight,
                                   ignore_index=IGNORE)
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            scheduler.step()
            bar.update()
            bar.set_postfix(epoch=epoch + 1, loss=f"{loss.item():.3f}")
        if checkpoint is not None:
            save_npz(checkpoint, _checkpoint_state(model, optimizer, epoch + 1, settings))
    bar.close()
    model.net.eval()
    return model


def evaluate_fcn(model, frames, progress=True):
    """Pixel precision and recall of the FCN's pedestrian (0) and vehicle (5) maps on labelled frames.

    Returns {class id: {"precision", "recall", "support"}}; pixels without ground truth are skipped.
    """
    confusion = np.zeros((N_OUTPUTS, N_OUTPUTS), np.int64)  # rows truth, columns prediction
    channel = np.zeros(int(OUTPUT_CLASSES.max()) + 2, np.int64)
    channel[OUTPUT_CLASSES.astype(np.int64) + 1] = np.arange(N_OUTPUTS)
    for frame in tqdm(frames, desc="FCN evaluation", unit="frame", disable=not progress):
        truth = fcn_targets(_frame_labels(frame, "evaluate_fcn"))
        predicted = channel[model.predict(frame.image).astype(np.int64) + 1]
        keep = truth != IGNORE
        confusion += np.bincount(truth[keep].astype(np.int64) * N_OUTPUTS + predicted[keep],
                                 minlength=N_OUTPUTS ** 2).reshape(N_OUTPUTS, N_OUTPUTS)
    scores = {}
    for k in (1, 2):
        true_positive = confusion[k, k]
        scores[int(OUTPUT_CLASSES[k])] = {
            "precision": float(true_positive / max(confusion[:, k].sum(), 1)),
            "recall": float(true_positive / max(confusion[k].sum(), 1)),
            "support": int(confusion[k].sum()),
        }
    return scores
