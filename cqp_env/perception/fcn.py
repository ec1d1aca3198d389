"""Foreground FCN of §4.3.1: a fully convolutional network marking pedestrians/cyclists and vehicles.

`ForegroundFCN` is a small network (~184 k weights, ~0.7 MB) trained by `cqp-env train-fcn`; it runs
on a downscaled copy of the image and returns a full-resolution map with −1 (none), 0 (pedestrian or
cyclist) or 5 (vehicle). `TorchvisionFCN` wraps torchvision's FCN-ResNet50 VOC model (the thesis used
the Pascal-trained FCN-32s) when the user has torchvision and its weights file. Weights are saved as
pickle-free `.npz` files of state-dict arrays. `superpixel_vote` turns either map into FrameProblem.fcn.
"""
from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

from cqp_env.core.classes import PEDESTRIAN, VEHICLE
from cqp_env.perception.superpixels import superpixel_majority
from cqp_env.perception.threads import torch_threads
from cqp_env.core.storage import load_npz, save_npz
# torchvision is imported inside TorchvisionFCN: it is optional, slow to load, and only that model needs it

# network output channel -> FrameProblem.fcn value
OUTPUT_CLASSES = np.array([-1, PEDESTRIAN, VEHICLE], dtype=np.int8)
N_OUTPUTS = len(OUTPUT_CLASSES)
CHANNEL_OF_BYTE = np.full(256, -1, np.int8)  # an int8 class's byte -> its output channel, −1 for no class
CHANNEL_OF_BYTE[OUTPUT_CLASSES.view(np.uint8)] = np.arange(N_OUTPUTS)
# Pascal VOC class ids of torchvision's segmentation models
VOC_PEDESTRIAN = (2, 14, 15)  # bicycle, motorbike, person
VOC_VEHICLE = (6, 7, 19)  # bus, car, train
RGB_MEAN = np.array([0.485, 0.456, 0.406], dtype=np.float32)
RGB_STD = np.array([0.229, 0.224, 0.225], dtype=np.float32)
FORMAT_VERSION = 2
INFERENCE_THREADS = 1  # torch intra-op threads for inference (see ForegroundFCN.logits)
PRETRAINED_PATH = Path(__file__).parent / "models" / "fcn.npz"


def _block(cin, cout, stride=1, dilation=1):
    return nn.Sequential(nn.Conv2d(cin, cout, 3, stride=stride, padding=dilation, dilation=dilation, bias=False),
                         nn.BatchNorm2d(cout), nn.ReLU(inplace=True))


class ForegroundNet(nn.Module):
    """Encoder to 1/16 resolution (dilated context at 1/16), class scores fused FCN-style with skips from
    1/8, 1/4 and 1/2, upsampled bilinearly to the input size."""

    def __init__(self, width=16):
        super().__init__()
        w = width
        self.down2 = nn.Sequential(_block(3, w, 2), _block(w, w))
        self.down4 = nn.Sequential(_block(w, 2 * w, 2), _block(2 * w, 2 * w))
        self.down8 = nn.Sequential(_block(2 * w, 4 * w, 2), _block(4 * w, 4 * w))
        self.down16 = nn.Sequential(_block(4 * w, 4 * w, 2), _block(4 * w, 4 * w, dilation=2),
                                    _block(4 * w, 4 * w, dilation=4))
        self.scores = nn.ModuleList(nn.Conv2d(c, N_OUTPUTS, 1) for c in (4 * w, 4 * w, 2 * w, w))

    def forward(self, x):
        """Class logits (B×3×H×W) for a normalised image batch (B×3×H×W)."""
        f2 = self.down2(x)
        f4 = self.down4(f2)
        f8 = self.down8(f4)
        f16 = self.down16(f8)
        scores = None
        for features, score in zip((f16, f8, f4, f2), self.scores):
            local = score(features)
            scores = local if scores is None else local + F.interpolate(
                scores, size=local.shape[-2:], mode="bilinear", align_corners=False)
        return F.interpolate(scores, size=x.shape[-2:], mode="bilinear", align_corners=False)


def image_tensor(images):
    """uint8 RGB images (B×H×W×3 or H×W×3) -> normalised float tensor B×3×H×W."""
    images = np.asarray(images)
    if images.ndim == 3:
        images = images[None]
    if images.ndim != 4 or images.shape[-1] != 3 or images.dtype != np.uint8:
        raise ValueError(f"image must be H×W×3 (or B×H×W×3) uint8 RGB, got {images.shape} {images.dtype}")
    normalised = (images.astype(np.float32) / 255.0 - RGB_MEAN) / RGB_STD
    return torch.from_numpy(np.ascontiguousarray(normalised.transpose(0, 3, 1, 2)))


def downscale(image, scale):
    """The image resized by `scale` (area interpolation), at least 8 pixels a side."""
    if scale == 1.0:
        return image
    height, width = image.shape[:2]
    size = (max(8, round(width * scale)), max(8, round(height * scale)))
    return cv2.resize(image, size, interpolation=cv2.INTER_AREA)


def _check_image(image):
    image = np.asarray(image)
    if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
        raise ValueError(f"image must be an H×W×3 uint8 RGB array, got {image.shape} {image.dtype}")
    return image


class ForegroundFCN:
    """The small foreground FCN with its input scale; `predict(image)` -> H×W int8 in {−1, 0, 5}.

    >>> import numpy as np
    >>> ForegroundFCN(seed=0).predict(np.zeros((64, 96, 3), np.uint8)).shape
    (64, 96)
    """

    def __init__(self, scale=0.5, width=16, seed=None):
        if not 0.0 < float(scale) <= 1.0:
            raise ValueError(f"scale must lie in (0, 1], got {scale}")
        if int(width) < 1:
            raise ValueError(f"width must be ≥ 1, got {width}")
        self.scale, self.width = float(scale), int(width)
        with torch.random.fork_rng(devices=[]):  # seed the initial weights without touching the global RNG
            if seed is not None:
                torch.manual_seed(seed)
            self.net = ForegroundNet(self.width).eval()

    def logits(self, image):
        """Class scores (background, pedestrian, vehicle) upsampled to the image, 3×H×W tensor.

        Runs in one torch thread (INFERENCE_THREADS) whatever the process's setting (cqp_env.perception.threads):
        two threads change the scores' last bits (≤ 4e-6), though not their argmax on the frames of
        benchmarks/prepare_digest.py.
        """
        image = _check_image(image)
        self.net.eval()
        with torch.inference_mode(), torch_threads(INFERENCE_THREADS):
            logits = self.net(image_tensor(downscale(image, self.scale)))
            return F.interpolate(logits, size=image.shape[:2], mode="bilinear", align_corners=False)[0]

    def probabilities(self, image):
        """Softmax over (background, pedestrian, vehicle) at full resolution, 3×H×W float32."""
        return torch.softmax(self.logits(image), dim=0).numpy()

    def predict(self, image):
        """Per-pixel foreground class: −1 none, 0 pedestrian/cyclist, 5 vehicle (H×W int8)."""
        return OUTPUT_CLASSES[channel_argmax(self.logits(image).numpy())]

    def save(self, path) -> Path:
        """Write weights and settings as a pickle-free `.npz`, atomically."""
        arrays = {f"state/{key}": value.detach().cpu().numpy() for key, value in self.net.state_dict().items()}
        arrays.update(scale=np.array(self.scale), width=np.array(self.width), format_version=np.array(FORMAT_VERSION))
        return save_npz(path, arrays)

    @classmethod
    def pretrained(cls) -> "ForegroundFCN":
        """The network shipped with the package (cqp_env/perception/models/fcn.npz), made by `cqp-env train-fcn`."""
        if not PRETRAINED_PATH.is_file():
            raise FileNotFoundError(f"{PRETRAINED_PATH}: no shipped FCN weights; run `cqp-env train-fcn` to make them")
        return cls.load(PRETRAINED_PATH)

    @classmethod
    def load(cls, path) -> "ForegroundFCN":
        """Read weights written by `save`; errors name the file and the offending field."""
        contents = load_npz(path, "FCN weights", ("scale", "width"), FORMAT_VERSION)
        model = cls(scale=float(contents["scale"]), width=int(contents["width"]))
        state = {key[len("state/"):]: torch.from_numpy(np.array(value)) for key, value in contents.items() if key.startswith("state/")}
        expected = model.net.state_dict()
        missing, unexpected = sorted(set(expected) - set(state)), sorted(set(state) - set(expected))
        if missing or unexpected:
            raise ValueError(f"{path}: weights do not match the network (missing {missing[:3]}, unexpected {unexpected[:3]})")
        for key, value in state.items():
            if value.shape != expected[key].shape:
                raise ValueError(f"{path}: field 'state/{key}' has shape {tuple(value.shape)}, expected {tuple(expected[key].shape)}")
        model.net.load_state_dict(state)
        model.net.eval()
        return model


class TorchvisionFCN:
    """torchvision's FCN-ResNet50 (Pascal VOC, 21 classes) with VOC person/bicycle/motorbike -> 0 and
    car/bus/train -> 5. Needs torchvision and a weights file (e.g. fcn_resnet50_coco-1167a1af.pth)."""

    def __init__(self, weights_path, scale=1.0):
        weights_path = Path(weights_path)
        try:
            from torchvision.models.segmentation import fcn_resnet50
        except ImportError as error:
            raise ImportError("TorchvisionFCN needs torchvision, which is not installed (pip install torchvision)") from error
        if not weights_path.is_file():
            raise FileNotFoundError(f"{weights_path}: FCN-ResNet50 weights file not found")
        if not 0.0 < float(scale) <= 1.0:
            raise ValueError(f"scale must lie in (0, 1], got {scale}")
        self.scale = float(scale)
        self.net = fcn_resnet50(weights=None, weights_backbone=None, num_classes=21, aux_loss=True)
        state = torch.load(weights_path, map_location="cpu", weights_only=True)
        self.net.load_state_dict(state)
        self.net.eval()
        lookup = np.full(21, -1, dtype=np.int8)
        lookup[list(VOC_PEDESTRIAN)] = PEDESTRIAN
        lookup[list(VOC_VEHICLE)] = VEHICLE
        self.lookup = lookup

    @torch.no_grad()
    def predict(self, image):
        """Per-pixel foreground class: −1 none, 0 pedestrian/cyclist, 5 vehicle (H×W int8)."""
        image = _check_image(image)
        logits = self.net(image_tensor(downscale(image, self.scale)))["out"]
        logits = F.interpolate(logits, size=image.shape[:2], mode="bilinear", align_corners=False)
        return self.lookup[logits[0].argmax(dim=0).numpy()]


def channel_argmax(scores):
    """argmax over the first axis of C×H×W scores, ties to the lower channel, as numpy/torch argmax.

    Channel by channel comparisons: a 3×375×1242 map takes ~3 ms, where torch's argmax(dim=0), a strided
    reduction, took ~65 ms."""
    best, index = scores[0].copy(), np.zeros(scores.shape[1:], np.intp)
    for channel in range(1, len(scores)):
        higher = scores[channel] > best
        index[higher] = channel
        np.maximum(best, scores[channel], out=best)
    return index


def superpixel_vote(foreground, superpixels, m, min_share=0.5):
    """FrameProblem.fcn: the FCN class covering most of each superpixel if its share ≥ min_share, else −1."""
    if not 0.0 < min_share <= 1.0:
        raise ValueError(f"min_share must lie in (0, 1], got {min_share}")
    foreground = np.asarray(foreground)
    if foreground.shape != superpixels.shape:
        raise ValueError(f"foreground map must have the superpixel map's shape {superpixels.shape}, got {foreground.shape}")
    # the map as int8 (values beyond it clipped to −128 or 127, neither a class), its bytes looked up
    codes = foreground if foreground.dtype == np.int8 else np.clip(foreground, -128, 127).astype(np.int8)
    index = CHANNEL_OF_BYTE[codes.view(np.uint8)]
    invalid = index < 0
    if invalid.any():
        raise ValueError(f"foreground map must hold −1, 0 or 5, got {np.unique(foreground[invalid])[:5].tolist()}")
    majority, share = superpixel_majority(index, superpixels, m, N_OUTPUTS)
    vote = OUTPUT_CLASSES[np.maximum(majority, 0)].astype(np.int64)
    vote[share < min_share] = -1
    return vote
