"""The seven semantic classes and the layout of the 21 CRF parameters Θ (Eq. 4.3)."""
import numpy as np

CLASS_NAMES = ("pedestrian_cyclist", "ground", "vegetation", "building", "sky", "vehicle", "unknown")
N_CLASSES = len(CLASS_NAMES)
PEDESTRIAN, GROUND, VEGETATION, BUILDING, SKY, VEHICLE, UNKNOWN = range(N_CLASSES)
UNLABELLED = 255  # label-image value of a pixel without ground truth
# one RGB colour per class for painted labellings, Cityscapes-like
CLASS_COLOURS = np.array([[220, 20, 60], [128, 64, 128], [107, 142, 35], [70, 70, 70], [70, 130, 180],
                          [0, 0, 142], [190, 153, 153]], np.uint8)

N_THETA = 3 * N_CLASSES
THETA_NAMES = tuple(
    f"{part}[{name}]" for part in ("unary", "on_diag", "off_diag") for name in CLASS_NAMES
)


def theta_parts(theta):
    """Split Θ into its (unary, on_diag, off_diag) blocks of 7 each."""
    theta = np.asarray(theta)
    if theta.shape[-1] != N_THETA:
        raise ValueError(f"theta must have {N_THETA} entries, got shape {theta.shape}")
    return theta[..., :N_CLASSES], theta[..., N_CLASSES:2 * N_CLASSES], theta[..., 2 * N_CLASSES:]


def initial_theta():
    """Θ at the start of learning: all ones, as in Algorithm 6."""
    return np.ones(N_THETA)
