# The shipped classifiers, by the provenance of the frames they are for (a source's `provenance`: frames written
# by `cqp-env synth` or rendered by `synthetic:` are "simulated", KITTI's own frames "real"). Paths are relative
# to this folder; `fcn: null` runs without the foreground FCN. Provenance and licences: README.md here.
simulated:
  plda: plda.npz
  fcn: fcn.npz
real:
  plda: real/plda.npz
  fcn: fcn.npz  # the simulator's FCN until the leave-one-sequence-out comparison (docs/kitti_io.md) decides
