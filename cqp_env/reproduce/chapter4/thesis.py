"""The thesis's numbers for Chapter 4 (§4.4, KITTI raw drives), as printed in Tables 4.2 and 4.3 and said of
Figures 4.2, 4.6, 4.8, 4.9 and 4.10, to stand beside ours."""

# Table 4.2: (CQP with fixed Θ, online CQP) per drive for macro precision, recall, per-class accuracy and F1.
TABLE_4_2 = {
    "0071": {"precision": (0.8440, 0.8676), "recall": (0.8793, 0.8987), "accuracy": (0.9493, 0.9562),
             "f1": (0.8237, 0.8481)},
    "0095": {"precision": (0.8501, 0.8938), "recall": (0.9350, 0.9393), "accuracy": (0.9496, 0.9642),
             "f1": (0.8435, 0.8884)},
    "0038": {"precision": (0.7454, 0.7860), "recall": (0.7135, 0.7780), "accuracy": (0.9317, 0.9441),
             "f1": (0.7284, 0.7814)},
    "0093": {"precision": (0.8534, 0.8767), "recall": (0.8390, 0.8624), "accuracy": (0.9503, 0.9601),
             "f1": (0.8458, 0.8692)},
}

# Table 4.3: drive_0093 per class, (CQP, online CQP) for precision, recall, accuracy, F1.
TABLE_4_3 = {
    "pedestrian_cyclist": {"precision": (0.8066, 0.7994), "recall": (0.5797, 0.7279), "accuracy": (0.9233, 0.9346),
                           "f1": (0.5184, 0.6375)},
    "ground": {"precision": (0.7223, 0.7805), "recall": (0.9095, 0.9379), "accuracy": (0.9145, 0.9363),
               "f1": (0.8335, 0.8687)},
    "vegetation": {"precision": (0.8923, 0.8949), "recall": (0.8830, 0.8658), "accuracy": (0.9705, 0.9707),
                   "f1": (0.8622, 0.8624)},
    "building": {"precision": (0.9527, 0.9515), "recall": (0.9210, 0.9219), "accuracy": (0.9050, 0.9124),
                 "f1": (0.8768, 0.8888)},
    "sky": {"precision": (0.6674, 0.6911), "recall": (0.8885, 0.8960), "accuracy": (0.9868, 0.9877),
            "f1": (0.7435, 0.7521)},
    "vehicle": {"precision": (0.8701, 0.8987), "recall": (0.8801, 0.8955), "accuracy": (0.9123, 0.9345),
                "f1": (0.8751, 0.8955)},
}

# What the thesis says of its figures (they print no numbers).
FIGURES = {
    "figure_4_2": "drive_0093: online CQP keeps a higher per-frame accuracy than fixed-Θ CQP, mostly by avoiding "
                  "its drops; accuracy on superpixels with reference labels is a little above that on those "
                  "without, with the same shape, so learning on the referenced part helps the rest.",
    "figure_4_6": "online − fixed accuracy is positive in almost all frames of every drive, with spikes where "
                  "fixed-Θ CQP drops; Table 4.2's gains are typically 2–3 points, up to 6.",
    "figure_4_8": "Θ moves from 1 to mostly stable values, jumps abruptly at the switch (drive_0093 → drive_0071, "
                  "'A') and settles again.",
    "figure_4_9": "over the first 50 frames after the switch, online CQP is above partial-online CQP (Θ kept "
                  "from the switch), and both are above fixed-Θ CQP.",
    "figure_4_10": "drive_0038: the segmentation quality stays very stable for B = 10 or more images per update step.",
}
