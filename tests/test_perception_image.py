"""Image-side perception: SLIC superpixels, Table 3.1 features, pLDA, Eq. 4.1 fusion, the CRF graph, the FCN."""
from pathlib import Path

import cv2
import numpy as np
import pytest
from scipy.spatial.distance import pdist, squareform

from cqp_env.core.classes import N_CLASSES, PEDESTRIAN, UNLABELLED, VEHICLE
from cqp_env.perception.bhattacharyya import row_bhattacharyya
from cqp_env.perception.features import FEATURE_LAYOUT, N_BINS, N_FEATURES, superpixel_features
from cqp_env.perception.fcn import OUTPUT_CLASSES, ForegroundFCN, TorchvisionFCN, channel_argmax, superpixel_vote
from cqp_env.perception.graph import build_graph, dissimilarity, neighbour_edges, neighbour_threshold
from cqp_env.perception.plda import PLDA
from cqp_env.perception.superpixels import (slic_superpixels, superpixel_centroids, superpixel_majority,
                                            superpixel_quality, superpixel_sizes)
from cqp_env.perception.training import fcn_targets, train_fcn
from cqp_env.perception.unary import fuse_unaries

KITTI_IMAGES = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "kitti_object" / "training" / "image_2"
needs_kitti = pytest.mark.skipif(not KITTI_IMAGES.is_dir(), reason=f"real KITTI sample data not found at {KITTI_IMAGES}")


@pytest.fixture(scope="module")
def kitti():
    """A real KITTI image with its SLIC superpixels, centroids, sizes and features."""
    image = cv2.cvtColor(cv2.imread(str(KITTI_IMAGES / "000001.png")), cv2.COLOR_BGR2RGB)
    superpixels, m = slic_superpixels(image, n_segments=1600)
    centroids, size = superpixel_centroids(superpixels, m), superpixel_sizes(superpixels, m)
    return image, superpixels, m, centroids, size, superpixel_features(image, superpixels, m, centroids, size)


@pytest.fixture(scope="module")
def simulated_truth():
    """(image, label image) of two simulated frames, an urban street and a pedestrian zone."""
    synthetic = pytest.importorskip("cqp_env.sources.synthetic", reason="the simulated world is not installed")
    frames = [synthetic.SyntheticDrive(profile, seed=1, horizontal_resolution_deg=0.35).frame(3)
              for profile in ("urban-traffic", "pedestrian-zone")]
    return [(frame.image, frame.labels) for frame in frames]


def grid_superpixels(height, width, cell):
    """A superpixel map of cell×cell squares, ids row-major."""
    rows, cols = np.indices((height, width))
    return ((rows // cell) * (width // cell) + cols // cell).astype(np.int32), (height // cell) * (width // cell)


# ---------------------------------------------------------------------------------------------- superpixels
@needs_kitti
def test_slic_count_near_requested_on_kitti(kitti):
    image, superpixels, m, centroids, size, _ = kitti
    assert superpixels.shape == image.shape[:2] and superpixels.dtype == np.int32
    assert abs(m - 1600) < 0.15 * 1600
    assert np.array_equal(np.unique(superpixels), np.arange(m))
    assert size.sum() == superpixels.size
    for k in (0, m // 2, m - 1):  # centroids against a direct mean of pixel coordinates
        rows, cols = np.nonzero(superpixels == k)
        np.testing.assert_allclose(centroids[k], [cols.mean(), rows.mean()])


def test_slic_quality_matches_scikit_image_on_simulated_ground_truth(simulated_truth):
    """OpenCV's SLIC against scikit-image's at the same settings: boundary recall and undersegmentation
    error on the simulated ground truth no worse than a few percent."""
    from skimage.segmentation import slic

    for image, labels in simulated_truth:
        ours, m = slic_superpixels(image, 1600)
        reference = slic(image, n_segments=1600, compactness=20.0, sigma=1.0, min_size_factor=0.2, max_num_iter=10,
                         start_label=0)
        (recall, error), (ref_recall, ref_error) = (superpixel_quality(s, labels) for s in (ours, reference))
        print(f"\nm {m} vs {reference.max() + 1}; boundary recall {recall:.3f} vs {ref_recall:.3f}; "
              f"undersegmentation error {error:.4f} vs {ref_error:.4f}")
        assert abs(m - (reference.max() + 1)) < 0.1 * m
        assert recall > ref_recall - 0.03 and error < ref_error * 1.05


def test_superpixel_quality_on_hand_examples():
    truth = np.zeros((8, 8), np.uint8)
    truth[:, 4:] = 1
    assert superpixel_quality(truth.astype(np.int32), truth, tolerance=0) == (1.0, 0.0)
    one = np.zeros((8, 8), np.int32)  # one superpixel over two equal regions: half the pixels leak, no boundary
    assert superpixel_quality(one, truth) == (0.0, 1.0)
    shifted = np.zeros((8, 8), np.int32)
    shifted[:, 5:] = 1  # boundary one column off: found within 1 px; column 4 leaks from both sides
    recall, error = superpixel_quality(shifted, truth, tolerance=1)
    assert recall == 1.0 and error == pytest.approx(16 / 64)
    assert superpixel_quality(shifted, truth, tolerance=0)[0] == pytest.approx(0.5)


def test_slic_rejects_bad_image():
    with pytest.raises(ValueError, match="uint8"):
        slic_superpixels(np.zeros((20, 20, 3), np.float32))


def test_superpixel_majority_matches_counting():
    rng = np.random.default_rng(1)
    superpixels, m = grid_superpixels(12, 16, 4)
    values = rng.choice([0, 1, 2, UNLABELLED], size=superpixels.shape, p=[0.5, 0.2, 0.2, 0.1]).astype(np.uint8)
    values[:4, :4] = UNLABELLED  # superpixel 0 has no counted pixel
    majority, share = superpixel_majority(values, superpixels, m, 3, ignore=UNLABELLED)
    assert majority[0] == -1 and share[0] == 0
    for k in range(1, m):
        pixels = values[superpixels == k]
        counts = np.bincount(pixels[pixels != UNLABELLED], minlength=3)
        assert majority[k] == counts.argmax() and share[k] == pytest.approx(counts.max() / pixels.size)
    with pytest.raises(ValueError, match="0..2"):
        superpixel_majority(np.full(superpixels.shape, 7), superpixels, m, 3)


# ------------------------------------------------------------------------------------------------ features
@pytest.fixture(scope="module")
def flat_and_striped():
    """A 60×120 image: left half one flat colour, right half vertical stripes (horizontal gradients), 20×20 cells."""
    image = np.zeros((60, 120, 3), np.uint8)
    image[:, :60] = (200, 40, 90)
    image[:, 60:] = np.where((np.arange(60, 120) // 4) % 2 == 0, 230, 20)[None, :, None].astype(np.uint8)
    superpixels, m = grid_superpixels(60, 120, 20)
    return image, superpixels, m, superpixel_features(image, superpixels, m)


def test_feature_layout_covers_506_values(flat_and_striped):
    _, _, m, features = flat_and_striped
    assert features.shape == (m, N_FEATURES) == (m, 506) and features.dtype == np.float32
    covered = np.concatenate([np.arange(N_FEATURES)[s] for s in FEATURE_LAYOUT.values()])
    assert np.array_equal(np.sort(covered), np.arange(N_FEATURES))


def test_uniform_superpixel_has_no_gradient_mass(flat_and_striped):
    image, superpixels, m, features = flat_and_striped
    flat_cell = 6 + 1  # row 1, column 1: its 15×15 box lies inside the flat half
    magnitude = features[flat_cell, FEATURE_LAYOUT["grad_magnitude"]].reshape(3, N_BINS)
    orientation = features[flat_cell, FEATURE_LAYOUT["grad_orientation"]].reshape(3, N_BINS)
    np.testing.assert_allclose(magnitude[:, 0], 1.0)
    assert magnitude[:, 1:].sum() == 0 and orientation.sum() == 0
    striped_cell = 6 + 4  # row 1, column 4: vertical stripes, gradients along x -> orientation 0
    magnitude = features[striped_cell, FEATURE_LAYOUT["grad_magnitude"]].reshape(3, N_BINS)
    orientation = features[striped_cell, FEATURE_LAYOUT["grad_orientation"]].reshape(3, N_BINS)
    assert magnitude[:, 1:].sum() > 0.5
    np.testing.assert_allclose(orientation.sum(1), 1.0, rtol=1e-5)
    assert np.all(orientation[:, 0] > 0.99)
    transposed = superpixel_features(np.ascontiguousarray(image.transpose(1, 0, 2)), superpixels.T.copy(), m)
    orientation = transposed[striped_cell, FEATURE_LAYOUT["grad_orientation"]].reshape(3, N_BINS)
    assert np.all(orientation[:, N_BINS // 2] > 0.99)  # horizontal stripes: gradients along y, orientation π/2


@needs_kitti
def test_texture_histograms_match_numpy_histogram(kitti):
    image, _, m, centroids, _, features = kitti
    channels = image.astype(np.float32) / 8
    magnitude = np.hypot(cv2.Sobel(channels, cv2.CV_32F, 1, 0), cv2.Sobel(channels, cv2.CV_32F, 0, 1))
    for k in (5, m // 3, m - 7):
        x, y = np.rint(centroids[k]).astype(int)
        top = np.clip(y - 7, 0, image.shape[0] - 15)
        left = np.clip(x - 7, 0, image.shape[1] - 15)
        box = magnitude[top:top + 15, left:left + 15]
        for c in range(3):
            expected, _ = np.histogram(np.minimum(box[..., c], 127.999), bins=N_BINS, range=(0, 128))
            got = features[k, FEATURE_LAYOUT["grad_magnitude"]].reshape(3, N_BINS)[c]
            np.testing.assert_allclose(got, expected / 225, atol=1e-6)


@needs_kitti
def test_colour_and_location_features_mean_what_they_say(kitti):
    image, superpixels, m, centroids, _, features = kitti
    hsv_image = cv2.cvtColor(image, cv2.COLOR_RGB2HSV)
    hsv = features[:, FEATURE_LAYOUT["hsv_hist"]].reshape(m, 3, N_BINS)
    np.testing.assert_allclose(hsv.sum(2), 1.0, rtol=1e-5)
    for k in (0, m // 2, m - 1):
        pixels = image[superpixels == k] / 255.0
        np.testing.assert_allclose(features[k, FEATURE_LAYOUT["rgb_mean"]], pixels.mean(0), atol=1e-5)
        np.testing.assert_allclose(features[k, FEATURE_LAYOUT["rgb_std"]], pixels.std(0), atol=1e-4)
        hue_hist, _ = np.histogram(hsv_image[superpixels == k][:, 0], bins=N_BINS, range=(0, 180))
        np.testing.assert_allclose(hsv[k, 0], hue_hist / hue_hist.sum(), atol=1e-6)
    height, width = image.shape[:2]
    bins = np.arange(25) / 24
    loc_x, loc_y = features[:, FEATURE_LAYOUT["location_x"]], features[:, FEATURE_LAYOUT["location_y"]]
    np.testing.assert_allclose(loc_x.sum(1), 1, rtol=1e-5)
    np.testing.assert_allclose(loc_x @ bins, centroids[:, 0] / (width - 1), atol=1e-5)
    np.testing.assert_allclose(loc_y @ bins, centroids[:, 1] / (height - 1), atol=1e-5)


# ---------------------------------------------------------------------------------------------------- pLDA
@pytest.fixture(scope="module")
def blobs():
    rng = np.random.default_rng(0)
    classes = np.array([0, 1, 3, 5])  # 2, 4 and 6 absent from training
    y = rng.choice(classes, 600)
    X = rng.normal(size=(600, 30)) + 3.0 * np.eye(30)[y * 3]
    return X, y, classes


@pytest.mark.parametrize("solver, shrinkage", [("lsqr", "auto"), ("eigen", 0.2), ("svd", None)])
def test_plda_matches_sklearn(blobs, solver, shrinkage):
    from sklearn.discriminant_analysis import LinearDiscriminantAnalysis

    X, y, classes = blobs
    proba = PLDA(solver, shrinkage).fit(X[:400], y[:400]).predict_proba(X[400:])
    reference = LinearDiscriminantAnalysis(solver=solver, shrinkage=shrinkage).fit(X[:400], y[:400]).predict_proba(X[400:])
    assert proba.shape == (200, N_CLASSES) and np.all(np.isfinite(proba))
    np.testing.assert_allclose(proba.sum(1), 1.0)
    np.testing.assert_allclose(proba[:, classes] / proba[:, classes].sum(1, keepdims=True), reference, atol=1e-10)
    absent = np.setdiff1d(np.arange(N_CLASSES), classes)
    assert np.all(proba[:, absent] > 0) and np.all(proba[:, absent] < 1e-5)
    assert np.mean(proba.argmax(1) == y[400:]) > 0.8


def test_plda_two_classes_matches_sklearn(blobs):
    from sklearn.discriminant_analysis import LinearDiscriminantAnalysis

    X, y, _ = blobs
    y2 = np.where(y < 2, 1, 4)
    proba = PLDA().fit(X, y2).predict_proba(X)
    reference = LinearDiscriminantAnalysis(solver="lsqr", shrinkage="auto").fit(X, y2).predict_proba(X)
    np.testing.assert_allclose(proba[:, [1, 4]] / proba[:, [1, 4]].sum(1, keepdims=True), reference, atol=1e-10)


def test_plda_save_load_round_trip(blobs, tmp_path):
    X, y, _ = blobs
    model = PLDA().fit(X, y)
    loaded = PLDA.load(model.save(tmp_path / "plda.npz"))
    assert np.array_equal(loaded.predict_proba(X), model.predict_proba(X))
    assert not list(tmp_path.glob("*.tmp"))
    np.savez(tmp_path / "broken.npz", coef=np.zeros((2, 3)))
    with pytest.raises(ValueError, match=r"broken\.npz.*intercept"):
        PLDA.load(tmp_path / "broken.npz")
    (tmp_path / "truncated.npz").write_bytes((tmp_path / "plda.npz").read_bytes()[:100])
    with pytest.raises(ValueError, match=r"truncated\.npz: not a readable pLDA model file"):
        PLDA.load(tmp_path / "truncated.npz")
    with pytest.raises(ValueError, match="solver"):
        PLDA(solver="qr")
    with pytest.raises(ValueError, match=r"n×30"):
        model.predict_proba(X[:, :5])


# ------------------------------------------------------------------------------------------ unary (Eq. 4.1)
def test_fusion_on_hand_example():
    phi = np.array([[0.1, 0.2, 0.3, 0.1, 0.1, 0.1, 0.1],
                    [0.4, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1],
                    [0.0, 0.5, 0.0, 0.0, 0.0, 0.5, 0.0]])
    fused = fuse_unaries(phi, np.array([-1, PEDESTRIAN, VEHICLE]))
    np.testing.assert_allclose(fused[0], phi[0])  # Eq. 4.1e
    np.testing.assert_allclose(fused[1], [0.7, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05])  # 4.1a, 4.1b
    np.testing.assert_allclose(fused[2], [0.0, 0.25, 0.0, 0.0, 0.0, 0.75, 0.0])  # 4.1c, 4.1d (0.5·φ_j(y_j^p))
    with pytest.raises(ValueError, match="fcn must be"):
        fuse_unaries(phi, np.array([-1, 2, 5]))


# ---------------------------------------------------------------------------------------------------- graph
@needs_kitti
def test_graph_on_kitti_has_ten_neighbours(kitti):
    image, superpixels, m, centroids, size, features = kitti
    edges, dis, zeta = build_graph(image, superpixels, m, centroids, size, features)
    assert 2 * len(edges) / m == pytest.approx(10, abs=0.5)
    assert np.all(edges[:, 0] < edges[:, 1]) and len(np.unique(edges, axis=0)) == len(edges)
    assert dis.shape == (len(edges),) and dis.min() >= 0 and dis.max() <= 1
    distance = squareform(pdist(centroids))
    expected = np.argwhere(np.triu(distance < zeta, k=1))
    assert np.array_equal(edges, expected)


def test_neighbour_threshold_on_a_jittered_grid():
    rng = np.random.default_rng(3)
    grid = np.stack(np.meshgrid(np.arange(40), np.arange(30)), -1).reshape(-1, 2) * 10.0
    centroids = grid + rng.uniform(-2, 2, grid.shape)
    for neighbours in (4, 10, 20):
        edges = neighbour_edges(centroids, neighbour_threshold(centroids, neighbours))
        assert 2 * len(edges) / len(centroids) == pytest.approx(neighbours, abs=0.05)


def test_bhattacharyya_identical_disjoint_and_opencv():
    rng = np.random.default_rng(2)
    a, b = rng.random(150), rng.random(150)
    disjoint = np.r_[np.ones(75), np.zeros(75)]
    identical, apart, pair = row_bhattacharyya(np.stack([a, b, disjoint, disjoint[::-1]]), np.array([0, 2, 0]),
                                               np.array([0, 3, 1]))
    assert identical == pytest.approx(0.0, abs=1e-7)
    assert apart == pytest.approx(1.0)
    reference = cv2.compareHist(a.astype(np.float32), b.astype(np.float32), cv2.HISTCMP_BHATTACHARYYA)
    assert pair == pytest.approx(reference, abs=1e-5)


def test_dissimilarity_hand_example():
    edges = np.array([[0, 1], [0, 2]])
    mean_colour = np.array([[1.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [1.0, 0.0, 1.0]])  # 0,1: the cone's diameter
    centroids = np.array([[0.0, 0.0], [3.0, 4.0], [0.0, 0.0]])
    hist = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 0.0]])
    dis = dissimilarity(edges, mean_colour, centroids, hist, diagonal=10.0)
    np.testing.assert_allclose(dis, [(1 + 0.5 + 1) / 3, 0.0])


# ------------------------------------------------------------------------------------------------------ FCN
def test_fcn_forward_shape_and_save_load(tmp_path):
    model = ForegroundFCN(seed=0)
    image = np.random.default_rng(0).integers(0, 256, (75, 130, 3), dtype=np.uint8)
    probabilities = model.probabilities(image)
    assert probabilities.shape == (3, 75, 130)
    np.testing.assert_allclose(probabilities.sum(0), 1, rtol=1e-5)
    prediction = model.predict(image)
    assert prediction.shape == (75, 130) and prediction.dtype == np.int8
    assert set(np.unique(prediction)) <= {-1, PEDESTRIAN, VEHICLE}
    path = model.save(tmp_path / "fcn.npz")
    assert path.stat().st_size < 4_000_000
    assert np.array_equal(ForegroundFCN.load(path).probabilities(image), probabilities)
    with np.load(path) as data:
        contents = {key: data[key] for key in data.files}
    contents["state/score8.weight"] = np.zeros((3, 5, 1, 1), np.float32)
    np.savez(tmp_path / "bad.npz", **contents)
    with pytest.raises(ValueError, match=r"bad\.npz.*score8\.weight"):
        ForegroundFCN.load(tmp_path / "bad.npz")


@pytest.fixture
def one_torch_thread():
    """Small networks train faster on one thread than on two contended ones."""
    import torch

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


def test_fcn_learns_a_plain_foreground_task(one_torch_thread):
    """Red squares are vehicles, green bars pedestrians: a few seconds of training must find them."""
    rng = np.random.default_rng(0)
    images = rng.integers(60, 120, (8, 48, 72, 3)).astype(np.uint8)
    labels = np.full((8, 48, 72), 1, np.uint8)
    for k in range(8):
        r, c = rng.integers(2, 30), rng.integers(2, 50)
        images[k, r:r + 16, c:c + 16] = (220, 30, 30)
        labels[k, r:r + 16, c:c + 16] = VEHICLE
        r, c = rng.integers(2, 20), rng.integers(2, 64)
        images[k, r:r + 24, c:c + 6] = (30, 220, 30)
        labels[k, r:r + 24, c:c + 6] = PEDESTRIAN
    model = train_fcn(images, np.stack([fcn_targets(x) for x in labels]), epochs=30, batch_size=4, crop=(48, 72),
                      lr=1e-2, scale=1.0, width=8, progress=False)
    prediction = np.stack([model.predict(x) for x in images])
    for class_id in (PEDESTRIAN, VEHICLE):
        truth = labels == class_id
        hit = prediction == class_id
        assert (hit & truth).sum() / truth.sum() > 0.8 and (hit & truth).sum() / hit.sum() > 0.8


def test_fcn_training_resumes_after_an_interruption(tmp_path, monkeypatch, one_torch_thread):
    import cqp_env.perception.training as training

    rng = np.random.default_rng(1)
    images = rng.integers(0, 256, (4, 32, 48, 3)).astype(np.uint8)
    targets = rng.integers(0, 3, (4, 32, 48)).astype(np.uint8)
    settings = dict(epochs=3, batch_size=2, crop=(24, 40), scale=1.0, width=4, progress=False)
    straight = train_fcn(images, targets, **settings)

    save = training.save_npz

    def save_then_stop(path, arrays):
        save(path, arrays)
        if int(arrays["epoch"]) == 1:
            raise KeyboardInterrupt

    monkeypatch.setattr(training, "save_npz", save_then_stop)
    with pytest.raises(KeyboardInterrupt):
        train_fcn(images, targets, checkpoint=tmp_path / "ckpt.npz", **settings)
    monkeypatch.setattr(training, "save_npz", save)
    resumed = train_fcn(images, targets, checkpoint=tmp_path / "ckpt.npz", **settings)
    np.testing.assert_allclose(resumed.probabilities(images[0]), straight.probabilities(images[0]), atol=1e-5)
    with pytest.raises(ValueError, match="other settings"):
        train_fcn(images, targets, checkpoint=tmp_path / "ckpt.npz", **{**settings, "epochs": 4})


def test_per_frame_results_are_cached_by_source_identity(tmp_path):
    from cqp_env.perception.training import FrameSelection, per_frame_cached

    class Source:
        identity, rendered = "test-source", []

        def __len__(self):
            return 3

        def frame(self, i):
            self.rendered.append(i)
            return i

    source = Source()
    compute = lambda frame: {"value": np.array(frame * 10)}
    first = [int(r["value"]) for r in per_frame_cached(FrameSelection([source]), compute, "t", {}, tmp_path, False)]
    again = [int(r["value"]) for r in per_frame_cached(FrameSelection([source]), compute, "t", {}, tmp_path, False)]
    assert first == again == [0, 10, 20] and source.rendered == [0, 1, 2]  # the re-run renders nothing
    other = [int(r["value"]) for r in per_frame_cached(FrameSelection([source]), compute, "t", {"k": 1}, tmp_path, False)]
    assert other == first and source.rendered == [0, 1, 2, 0, 1, 2]  # new settings, new cache entries


def test_channel_argmax_matches_numpy_and_torch_with_ties():
    import torch

    scores = np.random.default_rng(0).standard_normal((3, 40, 50)).astype(np.float32)
    scores[1, :10] = scores[0, :10]  # two-way ties
    scores[2, 5:20] = np.maximum(scores[0, 5:20], scores[1, 5:20])  # three-way ties and 2 ≥ the others
    expected = scores.argmax(axis=0)
    assert np.array_equal(channel_argmax(scores), expected)
    assert np.array_equal(torch.from_numpy(scores).argmax(dim=0).numpy(), expected)


def test_superpixel_vote_hand_example():
    superpixels, m = grid_superpixels(4, 8, 4)  # two 4×4 superpixels
    foreground = np.full((4, 8), -1, np.int8)
    foreground[:, :3] = VEHICLE  # 12/16 of superpixel 0
    foreground[:2, 4:6] = PEDESTRIAN  # 4/16 of superpixel 1
    assert superpixel_vote(foreground, superpixels, m).tolist() == [VEHICLE, -1]
    assert superpixel_vote(foreground, superpixels, m, min_share=0.8).tolist() == [-1, -1]



def test_superpixel_vote_is_the_int64_lookup_one():
    """superpixel_vote as it was: the map widened to int64, shifted and looked up (int8 and int64 maps, random
    superpixels), and values that are no class refused whatever their integer type."""
    rng = np.random.default_rng(5)
    superpixels = rng.integers(0, 30, (12, 20)).repeat(4, 0).repeat(4, 1).astype(np.int32)
    lookup = np.full(int(OUTPUT_CLASSES.max()) + 2, -1, np.int64)
    lookup[OUTPUT_CLASSES.astype(np.int64) + 1] = np.arange(len(OUTPUT_CLASSES))
    for dtype in (np.int8, np.int64):
        foreground = rng.choice(OUTPUT_CLASSES, superpixels.shape, p=[0.5, 0.2, 0.3]).astype(dtype)
        foreground[superpixels < 5] = VEHICLE
        majority, share = superpixel_majority(lookup[foreground.astype(np.int64) + 1], superpixels, 30, 3)
        expected = OUTPUT_CLASSES[np.maximum(majority, 0)].astype(np.int64)
        expected[share < 0.5] = -1
        assert (expected >= 0).any()
        np.testing.assert_array_equal(superpixel_vote(foreground, superpixels, 30), expected)
    for bad, dtype in ((1, np.int8), (-128, np.int8), (261, np.int64), (-255, np.int64), (2**40, np.int64)):
        foreground = np.full(superpixels.shape, -1, dtype)
        foreground[3, 4] = bad
        with pytest.raises(ValueError, match=rf"−1, 0 or 5, got \[{bad}\]"):
            superpixel_vote(foreground, superpixels, 30)

def test_torchvision_fcn_loader(tmp_path):
    pytest.importorskip("torchvision", reason="torchvision is not installed; the FCN-ResNet50 loader is optional")
    with pytest.raises(FileNotFoundError, match="weights file not found"):
        TorchvisionFCN(tmp_path / "missing.pth")


# ------------------------------------------------------------------------------------------ simulated world
def synthetic_drive(profile, seed):
    try:
        from cqp_env.sources.synthetic import SyntheticDrive
    except ImportError as error:
        pytest.skip(f"the simulated world is not available ({error})")
    return SyntheticDrive(profile, seed=seed, horizontal_resolution_deg=2.0)  # coarse scan: only images are used


@pytest.fixture(scope="module")
def heldout_frame():
    """A frame of a simulated drive used neither by the tests' training nor by the shipped models."""
    return synthetic_drive("training", seed=101).frame(3)


@pytest.fixture(scope="module")
def heldout_samples(heldout_frame):
    """Superpixel features and majority labels of the held-out frame."""
    from cqp_env.perception.training import collect_plda_samples

    return collect_plda_samples([heldout_frame], n_segments=800, progress=False)


def test_plda_on_heldout_simulated_frames_beats_chance(heldout_samples):
    from cqp_env.perception.training import train_plda

    # lighting is drawn per drive, so training frames come from several drives (one drive alone overfits its light)
    frames = [synthetic_drive("training", seed=seed).frame(10 * seed) for seed in (1, 2, 3, 4, 5)]
    model, training_accuracy, n = train_plda(frames, n_segments=800, progress=False)
    X, y = heldout_samples
    accuracy = float(np.mean(model.predict(X) == y))
    majority_share = np.bincount(y).max() / len(y)
    print(f"pLDA trained on {n} superpixels (training accuracy {training_accuracy:.3f}); held-out accuracy "
          f"{accuracy:.3f} vs majority-class share {majority_share:.3f} on {len(y)} superpixels")
    assert accuracy > majority_share + 0.15 and accuracy > 0.6


def test_shipped_models_on_heldout_simulated_frames(heldout_frame, heldout_samples):
    from cqp_env.perception.training import evaluate_fcn

    from cqp_env.perception.fcn import PRETRAINED_PATH as FCN_PATH
    from cqp_env.perception.plda import PRETRAINED_PATH as PLDA_PATH

    if not (PLDA_PATH.is_file() and FCN_PATH.is_file()):
        pytest.skip(f"no shipped models at {PLDA_PATH.parent}")
    X, y = heldout_samples
    accuracy = float(np.mean(PLDA.pretrained().predict(X) == y))
    assert accuracy > np.bincount(y).max() / len(y) + 0.15
    assert PLDA.pretrained().predict_proba(X).shape == (len(y), N_CLASSES)
    scores = evaluate_fcn(ForegroundFCN.pretrained(), [heldout_frame], progress=False)
    print(f"shipped FCN on the held-out frame: {scores}")
    labelled = np.sum(heldout_frame.labels != UNLABELLED)
    for class_id in (PEDESTRIAN, VEHICLE):
        base_rate = scores[class_id]["support"] / labelled  # the precision of a guess without skill
        assert scores[class_id]["support"] > 0
        assert scores[class_id]["precision"] > min(10 * base_rate, 0.5) and scores[class_id]["recall"] > 0.1
