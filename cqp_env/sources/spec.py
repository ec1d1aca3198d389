"""Source specs: where frames come from, written as one string in scenario files and on the command line,
parsed once into a `SourceSpec` (kind, argument, options).

- `kitti:<path>` (or a bare `<path>` on the command line), the layout found in this order: a KITTI raw drive
  folder `.../<date>/<date>_drive_<id>_sync` -> `RawDrive`; a KITTI object folder holding `training/` (or the
  `training` folder itself) -> `ObjectDataset`; an odometry / SemanticKITTI sequence `ROOT/sequences/SS` (a
  `calib.txt` file) -> `OdometrySequence`; a labelled-image folder (`image/`, `label/`) -> `LabelledImages`
- `kitti:ROOT/sequences/SS?pixel_labels=PATH`: the sequence with the dense pixel labels of labelled-image folder
  PATH joined by the name `SS_FFFFFF.png` (PATH relative to the scenario file, like the sequence's)
- `kitti:<date>_drive_<id>` (no `/`): the raw drive `<root>/<date>/<date>_drive_<id>_sync` under the KITTI root
  ($CQP_ENV_KITTI, which `--kitti` sets, else `data/kitti/` under the working directory)
- `prepared:<dir>`: frames prepared by `cqp-env prepare` (read by cqp_env.online.source_problems)
- `synthetic:<profile>[?frames=N&seed=S&resolution=D&shift=NAME:SEVERITY[,NAME:SEVERITY…]]` -> `SyntheticSource`:
  the simulated world of a shipped profile or a profile YAML path, with drift overlays applied in the order given

`str(spec)` is the canonical text (options in the order above), so equal sources give equal cache keys.
Every source has len(), frame(i), iteration over Frames and a stable `identity` string for cache keys.
"""
from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass, replace
from pathlib import Path
from urllib.parse import parse_qsl

from cqp_env.sources.frame import Frame
from cqp_env.sources.kitti import DRIVE_NAME, KittiFormatError, LabelledImages, ObjectDataset, OdometrySequence, RawDrive
# the simulated world is imported inside the functions that use it: it loads open3d, which takes seconds, and
# `cqp-env --help` must not pay for it

KINDS = ("kitti", "prepared", "synthetic")
KITTI_OPTIONS = ("pixel_labels",)  # options of a kitti: spec, in canonical order; only odometry sequences take one
SYNTHETIC_DEFAULTS = {"frames": 100, "seed": 0, "resolution": 0.17, "shift": ()}  # in canonical order
DRIVE_ID = re.compile(r"(?P<date>\d{4}_\d{2}_\d{2})_drive_(?P<drive>[\w.+-]+)")  # a folder name ends in _sync instead
KITTI_ROOT_VARIABLE = "CQP_ENV_KITTI"
DEFAULT_KITTI_ROOT = Path("data") / "kitti"  # under the working directory: a clone and a wheel alike


class SourceSpecError(ValueError):
    """A source spec cannot be parsed or opened; the message quotes the spec and names the bad part."""


def kitti_root() -> Path:
    """Where `kitti:<date>_drive_<id>` drives are looked up: $CQP_ENV_KITTI (which `--kitti` sets), else
    data/kitti/ under the current working directory."""
    return Path(os.environ.get(KITTI_ROOT_VARIABLE) or Path.cwd() / DEFAULT_KITTI_ROOT).expanduser()


@dataclass(frozen=True)
class SourceSpec:
    """A parsed source spec: `kind` (kitti, prepared, synthetic), its `argument` (a path, a drive id or a
    profile) and the `options` given as (name, value) pairs in canonical order (the simulated world's, or a
    sequence's `pixel_labels` folder)."""

    kind: str
    argument: str
    options: tuple = ()

    @classmethod
    def parse(cls, text) -> SourceSpec:
        """Parse a spec (a string, a path or a SourceSpec); errors quote it and name the bad part."""
        if isinstance(text, SourceSpec):
            return text
        text = str(text)
        kind, sep, argument = text.partition(":")
        if not sep:  # a bare folder, as the command line may give it
            kind, argument = "kitti", text
        elif kind not in KINDS:
            raise SourceSpecError(f"source {text!r}: unknown kind {kind!r} (known: {', '.join(KINDS)})")
        if kind == "kitti":
            argument, _, query = argument.partition("?")
        if kind != "synthetic":
            if not argument:
                raise SourceSpecError(f"source {text!r}: no {'folder' if kind == 'prepared' else 'folder or drive'} "
                                      f"after '{kind}:'")
            return cls(kind, argument, _parse_kitti_options(text, query) if kind == "kitti" else ())
        profile, _, query = argument.partition("?")
        if not profile:
            raise SourceSpecError(f"source {text!r}: no profile after 'synthetic:'")
        return cls(kind, profile, _parse_options(text, query))

    def __str__(self) -> str:
        options = "&".join(f"{key}={_format_option(key, value)}" for key, value in self.options)
        return f"{self.kind}:{self.argument}" + (f"?{options}" if options else "")

    def option(self, name: str):
        """An option's value: as given, else its default (None for a kitti: option)."""
        return dict(self.options).get(name, None if self.kind == "kitti" else SYNTHETIC_DEFAULTS[name])

    def with_options(self, **values) -> SourceSpec:
        """This synthetic spec with some options set (e.g. a scenario segment's frames and seed)."""
        if self.kind != "synthetic" or not set(values) <= set(SYNTHETIC_DEFAULTS):
            raise SourceSpecError(f"source {str(self)!r}: cannot set options {sorted(values)}")
        merged = {**dict(self.options), **values}
        spec = replace(self, options=tuple((key, merged[key]) for key in SYNTHETIC_DEFAULTS if key in merged))
        if "_profile" in self.__dict__ and "shift" not in values:  # frames, seed and resolution leave it as it is
            object.__setattr__(spec, "_profile", self.__dict__["_profile"])
        return spec

    @property
    def names_profile_file(self) -> bool:
        """Whether a synthetic spec names a profile YAML file rather than a shipped profile."""
        return self.kind == "synthetic" and (Path(self.argument).suffix in (".yaml", ".yml") or "/" in self.argument)

    @property
    def drive_id(self):
        """The (date, drive) of a `kitti:<date>_drive_<id>` spec, found under the KITTI root; None for a path."""
        match = DRIVE_ID.fullmatch(self.argument) if self.kind == "kitti" else None
        return (match["date"], match["drive"]) if match and not self.argument.endswith("_sync") else None

    def resolved(self, base) -> SourceSpec:
        """The spec with its relative paths (a folder or a profile file, a `pixel_labels` folder) made absolute
        against folder `base`."""
        options = tuple((key, _absolute(value, base) if key == "pixel_labels" else value) for key, value in self.options)
        if self.drive_id or (self.kind == "synthetic" and not self.names_profile_file):
            return replace(self, options=options)
        return replace(self, argument=_absolute(self.argument, base), options=options)

    def folder(self) -> Path:
        """The folder a kitti: or prepared: spec names (a drive id is looked up under the KITTI root)."""
        if self.drive_id:
            date, drive = self.drive_id
            return kitti_root() / date / f"{date}_drive_{drive}_sync"
        return Path(self.argument).expanduser()

    def profile(self):
        """The Profile a synthetic spec names, with the overlays of its `shift` applied in order. It is read once
        per spec and kept with it (`with_options` passes it on), so that a scenario's profiles are read when the
        scenario is loaded and not again by its runs, its run keys or the sources it opens."""
        from cqp_env.sources.synthetic import ProfileError, load_profile
        from cqp_env.sources.synthetic.overlays import shifted

        if "_profile" not in self.__dict__:
            try:
                object.__setattr__(self, "_profile", shifted(load_profile(self.argument), self.option("shift")))
            except ProfileError as error:
                raise SourceSpecError(f"source {str(self)!r}: {error}") from None
        return self.__dict__["_profile"]


def _absolute(path: str, base) -> str:
    path = Path(path).expanduser()
    return str(path if path.is_absolute() else (Path(base) / path).resolve())


def _parse_kitti_options(text: str, query: str) -> tuple:
    """The `?pixel_labels=PATH` option of a kitti: spec (taken as written: a path is not URL-decoded)."""
    options = {}
    for pair in query.split("&") if query else ():
        key, sep, value = pair.partition("=")
        if key not in KITTI_OPTIONS:
            raise SourceSpecError(f"source {text!r}: unknown option {key!r} (known for kitti: {', '.join(KITTI_OPTIONS)})")
        if not sep or not value:
            raise SourceSpecError(f"source {text!r}: option {key!r} needs a folder ({key}=PATH)")
        if key in options:
            raise SourceSpecError(f"source {text!r}: option {key!r} given twice")
        options[key] = value
    return tuple((key, options[key]) for key in KITTI_OPTIONS if key in options)


def _parse_options(text: str, query: str) -> tuple:
    """The `?key=value&…` options of a synthetic spec, typed and checked, in canonical order."""
    try:
        pairs = parse_qsl(query, keep_blank_values=True, strict_parsing=True) if query else []
    except ValueError:
        raise SourceSpecError(f"source {text!r}: options {query!r} are not key=value pairs joined by '&'") from None
    options = {}
    for key, value in pairs:
        if key not in SYNTHETIC_DEFAULTS:
            raise SourceSpecError(f"source {text!r}: unknown option {key!r} (known: {', '.join(SYNTHETIC_DEFAULTS)})")
        if key in options:
            raise SourceSpecError(f"source {text!r}: option {key!r} given twice")
        options[key] = _parse_shift(text, value) if key == "shift" else _parse_number(text, key, value)
    return tuple((key, options[key]) for key in SYNTHETIC_DEFAULTS if key in options)


def _parse_number(text: str, key: str, value: str):
    try:
        number = float(value) if key == "resolution" else int(value)
    except ValueError:
        raise SourceSpecError(f"source {text!r}: option {key}={value!r} is not a number") from None
    if (key == "frames" and number < 1) or (key == "seed" and number < 0) or (
            key == "resolution" and not (math.isfinite(number) and number > 0)):
        raise SourceSpecError(f"source {text!r}: option {key}={value!r} is out of range")
    return number


def _parse_shift(text: str, value: str) -> tuple:
    """`NAME:SEVERITY[,NAME:SEVERITY…]` -> ((name, severity), …), names among the overlays, severities in [0, 1]."""
    from cqp_env.sources.synthetic.overlays import OVERLAYS

    shift = []
    for part in value.split(","):
        name, sep, severity = part.partition(":")
        if name not in OVERLAYS:
            raise SourceSpecError(f"source {text!r}: shift {part!r}: unknown overlay {name!r} "
                                  f"(known: {', '.join(OVERLAYS)})")
        try:
            number = float(severity) if sep else math.nan
        except ValueError:
            number = math.nan
        if not 0.0 <= number <= 1.0:
            raise SourceSpecError(f"source {text!r}: shift {part!r}: the severity must be a number in [0, 1] "
                                  f"(NAME:SEVERITY)")
        shift.append((name, number))
    return tuple(shift)


def _format_option(key: str, value) -> str:
    if key == "pixel_labels":
        return str(value)
    if key == "shift":
        return ",".join(f"{name}:{severity!r}" for name, severity in value)
    return repr(value) if key == "resolution" else str(value)


class SyntheticSource:
    """The first `frames` frames of one simulated drive of a spec's profile (overlays applied)."""

    provenance = "simulated"
    has_scans = True

    def __init__(self, spec):
        from cqp_env.sources.synthetic import SyntheticDrive

        spec = SourceSpec.parse(spec)
        # the canonical spec with every option but an empty shift written out
        self.spec = spec.with_options(**{key: spec.option(key) for key in ("frames", "seed", "resolution")})
        self.frames = spec.option("frames")
        self.drive = SyntheticDrive(spec.profile(), seed=spec.option("seed"),
                                    horizontal_resolution_deg=spec.option("resolution"))

    @property
    def identity(self) -> str:
        """The canonical spec plus a fingerprint of the profile's knobs and the world's code version, so that editing
        a profile or the world changes it."""
        from cqp_env.sources.synthetic import WORLD_VERSION

        return f"{self.spec}#profile={self.drive.profile.digest()}#world={WORLD_VERSION}"

    @property
    def calibration(self):
        return self.drive.calibration

    def __len__(self) -> int:
        return self.frames

    def __iter__(self):
        return (self.frame(i) for i in range(len(self)))

    def frame(self, index: int) -> Frame:
        if not 0 <= index < self.frames:
            raise IndexError(f"{self.identity}: frame {index} out of range 0..{self.frames - 1}")
        return self.drive.frame(index)


def open_source(spec):
    """Open the frame source a spec names (see the module docstring); errors quote the spec."""
    text = str(spec)
    spec = SourceSpec.parse(spec)
    if spec.kind == "synthetic":
        return SyntheticSource(spec)
    if spec.kind == "prepared":
        raise SourceSpecError(f"source {text!r}: prepared frames are CRF problems, not camera and laser frames")
    path = spec.folder()
    if not path.is_dir():
        if spec.drive_id:
            raise SourceSpecError(f"source {text!r}: no drive folder {path} under the KITTI root "
                                  f"(${KITTI_ROOT_VARIABLE} or --kitti)")
        raise SourceSpecError(f"source {text!r}: no such folder, and not 'synthetic:<profile>'")
    pixel_labels = spec.option("pixel_labels")
    try:
        layout = _kitti_layout(path)
        if pixel_labels is not None and layout is not OdometrySequence:
            raise SourceSpecError(f"source {text!r}: option pixel_labels is for odometry sequences "
                                  "(ROOT/sequences/SS with calib.txt), not this folder's layout")
        if layout is OdometrySequence:
            return OdometrySequence(path, pixel_labels=pixel_labels)
        if layout is ObjectDataset:
            return ObjectDataset(path) if (path / "training" / "velodyne").is_dir() else ObjectDataset(path.parent, path.name)
        if layout is not None:
            return layout(path)
    except KittiFormatError as error:
        raise SourceSpecError(f"source {text!r}: {error}") from error
    raise SourceSpecError(f"source {text!r}: neither a KITTI raw drive (<date>_drive_<id>_sync), a KITTI object "
                          "folder (training/velodyne), an odometry sequence (calib.txt, image_2/) nor a labelled-image "
                          "folder (image/, label/)")


def source_has_scans(spec) -> bool:
    """Whether a kitti: or synthetic: source's frames have laser scans, told by its layout without reading it: a
    labelled-image folder has none, an odometry sequence has them when it has velodyne/."""
    spec = SourceSpec.parse(spec)
    if spec.kind != "kitti" or not spec.folder().is_dir():
        return True
    layout = _kitti_layout(spec.folder())
    return layout is not LabelledImages and (layout is not OdometrySequence or (spec.folder() / "velodyne").is_dir())


def _kitti_layout(path: Path):
    """The reader of a KITTI folder's layout, tested in this order (an object split also has image_2/ and
    velodyne/, so it comes before the odometry sequence), or None."""
    if DRIVE_NAME.match(path.name) or (path / "image_02").is_dir():
        return RawDrive
    if (path / "training" / "velodyne").is_dir() or ((path / "velodyne").is_dir() and (path / "calib").is_dir()):
        return ObjectDataset
    if (path / "calib.txt").is_file():
        return OdometrySequence
    if (path / "image").is_dir() and (path / "label").is_dir():
        return LabelledImages
    return None
