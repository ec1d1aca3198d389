"""The KITTI I/O (docs/kitti_io.md, "Throughput"): the real object frames read, a simulated drive of two frames
written in the raw layout (its frames simulated beforehand) and read back with RawDrive, and `cqp-env synth`'s
work end to end, simulating and writing, with one and with two worker processes (docs/simulated-world.md)."""
import pytest

from cqp_env.sources import ObjectDataset, RawDrive

from test_perception import KITTI_OBJECT

FRAMES = 2
SYNTH_FRAMES = 4  # two a worker: each worker's start-up is in the figure, as in a short `cqp-env synth`


class Replay:
    """Frames simulated beforehand, served with a drive's interface: the writer's own cost is timed."""

    def __init__(self, calibration, frames):
        self.calibration, self.frames = calibration, frames

    def frame(self, index):
        return self.frames[index]


@pytest.fixture(scope="module")
def simulated():
    """FRAMES frames of a simulated drive, simulated beforehand."""
    from cqp_env.sources.synthetic import SyntheticDrive  # open3d: the simulated world's ray casting

    drive = SyntheticDrive("urban-traffic", seed=0)
    return Replay(drive.calibration, [drive.frame(i) for i in range(FRAMES)])


def writer(simulated, folder):
    from cqp_env.sources.synthetic.writer import RawDriveWriter, drive_id

    return RawDriveWriter(simulated, folder, drive_id("urban-traffic", 0))


@pytest.fixture(scope="module")
def written(simulated, tmp_path_factory):
    """The simulated drive written in the raw layout; its folder."""
    drive = writer(simulated, tmp_path_factory.mktemp("drive"))
    drive.write(FRAMES, progress=False)
    return drive.path


def test_write_raw_drive(timed, simulated, tmp_path):
    """Every frame's KITTI files (image, labels, scan, point labels, OXTS) written into a fresh folder."""
    folders = iter(range(10))

    def setup():
        return (writer(simulated, tmp_path / str(next(folders))),), {}

    timed.pedantic(lambda drive: drive.write(FRAMES, progress=False), setup=setup, rounds=3)


def test_read_object_frame(timed):
    if not KITTI_OBJECT.exists():
        pytest.skip(f"{KITTI_OBJECT}: the real KITTI object frames are absent")
    data = ObjectDataset(KITTI_OBJECT)
    timed.pedantic(lambda: [data.frame(i) for i in range(len(data))], rounds=3)


def test_read_raw_drive(timed, written):
    """Every frame of the written drive read back, labels included."""
    timed.pedantic(lambda: list(RawDrive(written)), rounds=3)


@pytest.mark.parametrize("workers", [1, 2])
def test_synth_drive(timed, workers, tmp_path):
    """SYNTH_FRAMES frames of urban-traffic simulated and written at full resolution (write_synthetic_drive, what
    `cqp-env synth` runs), into a fresh folder, worker processes started within the figure."""
    from cqp_env.sources.synthetic.writer import write_synthetic_drive

    folders = iter(range(10))

    def setup():
        return ("urban-traffic", tmp_path / str(next(folders)), SYNTH_FRAMES), {"progress": False, "workers": workers}

    timed.pedantic(write_synthetic_drive, setup=setup, rounds=2)
