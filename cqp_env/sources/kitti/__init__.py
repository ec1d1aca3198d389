"""Strict readers of the KITTI raw-drive, 3D-object, odometry / SemanticKITTI and labelled-image layouts, yielding
`Frame`s.

Every malformed or missing input raises `KittiFormatError` naming the file (and the key or field),
so that a truncated download or a stray file is reported where it is, not as a shape error later.
"""
from cqp_env.sources.kitti.calibration import (
    CAM_TO_CAM_KEYS,
    IMU_TO_VELO_KEYS,
    OBJECT_CALIB_KEYS,
    VELO_TO_CAM_KEYS,
    read_calib_file,
    read_object_calibration,
    read_raw_calibration,
)
from cqp_env.sources.kitti.files import (
    KittiFormatError,
    files_digest,
    read_image,
    read_label_image,
    read_point_labels,
    read_velodyne,
)
from cqp_env.sources.kitti.labelled import (
    CLASS_COLOURS_FILE,
    PALETTE_CLASSES,
    LabelledImages,
    colour_labels,
    read_class_colours,
)
from cqp_env.sources.kitti.objects import (
    OBJECT_TYPES,
    ObjectDataset,
    ObjectLabel,
    read_object_labels,
    rect_to_velo,
    velo_to_rect,
)
from cqp_env.sources.kitti.odometry import (
    ODOMETRY_CALIB_KEYS,
    SEMANTIC_KITTI_CLASSES,
    OdometrySequence,
    read_odometry_calibration,
    read_semantic_labels,
)
from cqp_env.sources.kitti.oxts import EARTH_RADIUS, OXTS_FIELDS, mercator, oxts_pose, oxts_rotation, read_oxts
from cqp_env.sources.kitti.raw import DRIVE_NAME, SIMULATED_MARKER, RawDrive, read_timestamps

__all__ = ["CAM_TO_CAM_KEYS", "CLASS_COLOURS_FILE", "DRIVE_NAME", "EARTH_RADIUS", "IMU_TO_VELO_KEYS",
           "OBJECT_CALIB_KEYS", "OBJECT_TYPES", "ODOMETRY_CALIB_KEYS", "OXTS_FIELDS", "PALETTE_CLASSES",
           "SEMANTIC_KITTI_CLASSES", "SIMULATED_MARKER", "VELO_TO_CAM_KEYS", "KittiFormatError", "LabelledImages",
           "ObjectDataset", "ObjectLabel", "OdometrySequence", "RawDrive", "colour_labels", "files_digest", "mercator",
           "oxts_pose", "oxts_rotation", "read_calib_file", "read_class_colours", "read_image", "read_label_image",
           "read_object_calibration", "read_object_labels", "read_odometry_calibration", "read_oxts",
           "read_point_labels", "read_raw_calibration", "read_semantic_labels", "read_timestamps", "read_velodyne",
           "rect_to_velo", "velo_to_rect"]
