"""A folder of labelled camera images, `PATH/image/*.png` and `PATH/label/*.png` of the same names, read into
scanless `Frame`s: the layout of hand-labelled KITTI sets such as the Zagreb one (Krešo et al., GCPR 2016).

Label PNGs are single-channel class ids of `cqp_env.core.classes` (255 = unlabelled), or, when `PATH/class_colors.txt`
exists, colour PNGs (RGB, or RGBA whose transparent pixels are unlabelled) in that file's palette: alternating
lines, a class name then "R G B". Palette names map to the seven classes by `PALETTE_CLASSES`; a pixel off the
palette (anti-aliasing) takes the nearest palette colour. Images may have any size.
"""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from cqp_env.core.classes import BUILDING, CLASS_NAMES, GROUND, N_CLASSES, PEDESTRIAN, SKY, UNKNOWN, UNLABELLED, VEGETATION, VEHICLE
from cqp_env.sources.frame import Frame
from cqp_env.sources.kitti.files import KittiFormatError, decode_png, files_digest, read_image, read_label_image, read_text

CLASS_COLOURS_FILE = "class_colors.txt"
# palette class name -> class id (UNLABELLED: not scored): the CamVid-style names of the Zagreb KITTI labels
# (docs/kitti_real.md "Labelled-image folders": pedestrian, cyclist → pedestrian_cyclist; road, sidewalk → ground; building, fence →
# building; pole, sign → unknown) and this project's own names
PALETTE_CLASSES = {
    "sky": SKY, "building": BUILDING, "road": GROUND, "sidewalk": GROUND, "fence": BUILDING,
    "vegetation": VEGETATION, "grass": VEGETATION, "pole": UNKNOWN, "car": VEHICLE, "sign": UNKNOWN,
    "pedestrian": PEDESTRIAN, "cyclist": PEDESTRIAN, "ignore": UNLABELLED, "void": UNLABELLED,
    "unlabelled": UNLABELLED, **{name: k for k, name in enumerate(CLASS_NAMES)},
}
SEQUENCE_FRAME_NAME = re.compile(r"(?P<sequence>\d{2})_(?P<frame>\d{6})")  # SS_FFFFFF, as the Zagreb set names them


def read_class_colours(path) -> tuple[np.ndarray, np.ndarray]:
    """A `class_colors.txt` palette: (colours K×3 uint8 RGB, class id K) with black always unlabelled."""
    path = Path(path)
    lines = [(number, line.strip()) for number, line in enumerate(read_text(path).splitlines(), 1) if line.strip()]
    if len(lines) % 2:
        raise KittiFormatError(f"{path}:{lines[-1][0]}: class name {lines[-1][1]!r} has no 'R G B' line after it")
    colours, classes = [(0, 0, 0)], [UNLABELLED]
    for (name_line, name), (number, rgb) in zip(lines[::2], lines[1::2]):
        if name.lower() not in PALETTE_CLASSES:
            raise KittiFormatError(f"{path}:{name_line}: unknown class name {name!r} "
                                   f"(known: {', '.join(sorted(PALETTE_CLASSES))})")
        values = rgb.split()
        if len(values) != 3 or not all(v.isdigit() and int(v) <= 255 for v in values):
            raise KittiFormatError(f"{path}:{number}: colour of {name!r} must be 'R G B' in 0..255, got {rgb!r}")
        colour = tuple(int(v) for v in values)
        if colour in colours[1:]:
            raise KittiFormatError(f"{path}:{number}: colour {rgb!r} of {name!r} is listed twice")
        if colour == (0, 0, 0):  # black is unlabelled however it is named
            continue
        colours.append(colour)
        classes.append(PALETTE_CLASSES[name.lower()])
    return np.array(colours, np.uint8), np.array(classes, np.uint8)


def colour_labels(path, palette: tuple[np.ndarray, np.ndarray], shape) -> np.ndarray:
    """A colour label PNG (RGB or RGBA) as H×W class ids: every pixel takes its nearest palette colour's class."""
    stored = decode_png(path)
    if stored.dtype != np.uint8 or stored.ndim != 3 or stored.shape[2] not in (3, 4):
        raise KittiFormatError(f"{path}: a colour label image is 8-bit RGB or RGBA "
                               f"(class_colors.txt is beside it), got shape {stored.shape} {stored.dtype}")
    if stored.shape[:2] != tuple(shape):
        raise KittiFormatError(f"{path}: label image is {stored.shape[:2]}, the camera image is {tuple(shape)}")
    rgb = stored[..., 2::-1].astype(np.int64)  # OpenCV stores BGR(A)
    codes = (rgb[..., 0] << 16) | (rgb[..., 1] << 8) | rgb[..., 2]
    unique, inverse = np.unique(codes.ravel(), return_inverse=True)
    seen = np.stack([unique >> 16, (unique >> 8) & 255, unique & 255], axis=1)
    colours, classes = palette
    distance = ((seen[:, None, :] - colours[None, :, :].astype(np.int64)) ** 2).sum(axis=2)
    labels = classes[distance.argmin(axis=1)][inverse].reshape(codes.shape)
    if stored.shape[2] == 4:
        labels[stored[..., 3] == 0] = UNLABELLED
    return labels


def class_id_labels(path, shape) -> np.ndarray:
    """A single-channel label PNG of class ids 0..6 (255 = unlabelled); another id is an error naming it."""
    labels = read_label_image(path, shape)
    bad = (labels >= N_CLASSES) & (labels != UNLABELLED)
    if bad.any():
        raise KittiFormatError(f"{path}: class ids must lie in 0..{N_CLASSES - 1} or be {UNLABELLED}, found "
                               f"{np.unique(labels[bad])[:5].tolist()} (colour labels need {CLASS_COLOURS_FILE} beside "
                               "image/ and label/)")
    return labels


class LabelledImages:
    """Labelled camera images `PATH/image/NAME.png` + `PATH/label/NAME.png`, in name order, as scanless Frames.

    A frame has no scan (`points` 0×4, `calib` None): no laser constraints or reference labels, which is
    enough for training classifiers and scoring segmentations, not for online learning (`has_scans` False).
    A name `SS_FFFFFF` (odometry sequence SS, frame FFFFFF) gives `Frame.drive` SS and `Frame.index` FFFFFF;
    other names give the name and the position.

    >>> images = LabelledImages("kitti_unizg/test")      # doctest: +SKIP
    >>> images.frame(0).labels.shape, images.names[0]    # doctest: +SKIP
    ((376, 1241), '00_000000')
    """

    provenance = "real"
    has_scans = False

    def __init__(self, path):
        self.path = Path(path)
        folders = {name: self.path / name for name in ("image", "label")}
        for name, folder in folders.items():
            if not folder.is_dir():
                raise KittiFormatError(f"{folder}: folder is missing (a labelled-image folder holds image/ and label/)")
        images = sorted(p.stem for p in folders["image"].glob("*.png"))
        labels = sorted(p.stem for p in folders["label"].glob("*.png"))
        if not images:
            raise KittiFormatError(f"{folders['image']}: holds no .png images")
        for name in sorted(set(images) ^ set(labels)):
            folder = "label" if name in images else "image"
            raise KittiFormatError(f"{folders[folder] / (name + '.png')}: file is missing "
                                   f"({'image' if folder == 'label' else 'label'}/{name}.png has no partner)")
        self.names = images
        colours = self.path / CLASS_COLOURS_FILE
        self.palette = read_class_colours(colours) if colours.is_file() else None

    @property
    def identity(self) -> str:
        """Layout, resolved path, frame count and a digest of the label files (and palette), for cache keys."""
        files = [self.label_file(name) for name in self.names]
        if self.palette is not None:
            files.append(self.path / CLASS_COLOURS_FILE)
        return f"kitti-labelled:{self.path.resolve()}#frames={len(self)}#labels={files_digest(files)}"

    def __len__(self) -> int:
        return len(self.names)

    def __iter__(self):
        return (self.frame(i) for i in range(len(self)))

    def label_file(self, name: str) -> Path:
        """The label PNG of image `name` (without the suffix)."""
        return self.path / "label" / f"{name}.png"

    def labels(self, name: str, shape) -> np.ndarray:
        """The class-id label image (H×W uint8, 255 = unlabelled) of image `name`, whose size is `shape`."""
        path = self.label_file(name)
        return class_id_labels(path, shape) if self.palette is None else colour_labels(path, self.palette, shape)

    def pixel_labels(self, index: int, shape) -> np.ndarray:
        """The label image of the frame at `index`, whose camera image is `shape` (what it is scored on)."""
        return self.labels(self.names[index], shape)

    def frame(self, index: int) -> Frame:
        """The image and label image of the frame at `index` (no scan)."""
        if not 0 <= index < len(self):
            raise IndexError(f"{self.path}: frame {index} out of range 0..{len(self) - 1}")
        name = self.names[index]
        image = read_image(self.path / "image" / f"{name}.png")
        match = SEQUENCE_FRAME_NAME.fullmatch(name)
        drive, number = (match["sequence"], int(match["frame"])) if match else (name, index)
        return Frame(image=image, points=np.zeros((0, 4), np.float32), calib=None, drive=drive, index=number,
                     labels=self.labels(name, image.shape[:2]),
                     meta={"source": "kitti_labelled", "name": name, "provenance": self.provenance})
