"""The paper's reported numbers (Tables 2, 4 and 5), to print beside ours. Not targets."""

from __future__ import annotations

# The order of the paper's tables: rows by task, then algorithm.
PAPER_TASK_ORDER = ("pendulum", "reacher", "pusher", "fetch-reach")
PAPER_ALGO_ORDER = ("ddpg", "td3", "sac", "ppo")

# Table 4 (as typeset): success rate % and mean episode length, per task / algorithm /
# reward: (success %, length).
PAPER_TABLE4: dict[str, dict[str, dict[str, tuple[float, float]]]] = {
    "pendulum": {
        "ddpg": {
            "dense": (98, 62.36),
            "sparse": (96, 59.68),
            "visual-dense": (96, 63.18),
            "visual-sparse": (87, 53.88),
        },
        "td3": {
            "dense": (100, 62.53),
            "sparse": (87, 60.56),
            "visual-dense": (99, 58.19),
            "visual-sparse": (87, 63.9),
        },
        "sac": {
            "dense": (95, 66.37),
            "sparse": (75, 61.76),
            "visual-dense": (99, 62.7),
            "visual-sparse": (38, 61.12),
        },
        "ppo": {
            "dense": (1, 60.77),
            "sparse": (2, 61.19),
            "visual-dense": (2, 51.86),
            "visual-sparse": (4, 61.66),
        },
    },
    "reacher": {
        "ddpg": {
            "dense": (100, 51.87),
            "sparse": (97, 53.79),
            "visual-dense": (45, 82.16),
            "visual-sparse": (62, 75.35),
        },
        "td3": {
            "dense": (98, 54.64),
            "sparse": (8, 97.28),
            "visual-dense": (52, 78.34),
            "visual-sparse": (33, 83.99),
        },
        "sac": {
            "dense": (98, 52.93),
            "sparse": (97, 56.09),
            "visual-dense": (45, 80.38),
            "visual-sparse": (47, 73.95),
        },
        "ppo": {
            "dense": (6, 98.13),
            "sparse": (8, 95.01),
            "visual-dense": (11, 95.12),
            "visual-sparse": (10, 95.6),
        },
    },
    "pusher": {
        "ddpg": {
            "dense": (91, 60.44),
            "sparse": (90, 59.94),
            "visual-dense": (80, 60.52),
            "visual-sparse": (72, 69.38),
        },
        "td3": {
            "dense": (92, 62.8),
            "sparse": (87, 67.95),
            "visual-dense": (83, 66.25),
            "visual-sparse": (80, 69.89),
        },
        "sac": {
            "dense": (95, 58.17),
            "sparse": (90, 63.16),
            "visual-dense": (87, 67.21),
            "visual-sparse": (84, 63.1),
        },
        "ppo": {
            "dense": (2, 99.46),
            "sparse": (19, 91.78),
            "visual-dense": (4, 98.78),
            "visual-sparse": (14, 95.27),
        },
    },
    "fetch-reach": {
        "ddpg": {
            "dense": (91, 52.23),
            "sparse": (88, 60.95),
            "visual-dense": (58, 73.25),
            "visual-sparse": (51, 74.78),
        },
        "td3": {
            "dense": (94, 53.87),
            "sparse": (82, 58.07),
            "visual-dense": (64, 67.53),
            "visual-sparse": (65, 68.13),
        },
        "sac": {
            "dense": (81, 58.52),
            "sparse": (82, 62.5),
            "visual-dense": (72, 67.83),
            "visual-sparse": (59, 75.29),
        },
        "ppo": {
            "dense": (90, 52.75),
            "sparse": (4, 98.11),
            "visual-dense": (13, 92.95),
            "visual-sparse": (4, 97.41),
        },
    },
}

# Table 5: test time per step in ms, oracle (dense or sparse) vs visual, per task / algorithm.
PAPER_TABLE5_TEST_MS: dict[str, dict[str, tuple[float, float]]] = {
    "pendulum": {
        "ddpg": (17.03, 46.02),
        "td3": (17.28, 33.15),
        "sac": (16.22, 33.90),
        "ppo": (16.75, 43.35),
    },
    "reacher": {
        "ddpg": (16.53, 45.60),
        "td3": (17.42, 43.55),
        "sac": (17.75, 47.63),
        "ppo": (17.18, 49.03),
    },
    "pusher": {
        "ddpg": (17.54, 44.53),
        "td3": (17.09, 45.17),
        "sac": (15.84, 47.93),
        "ppo": (16.76, 46.59),
    },
    "fetch-reach": {
        "ddpg": (16.14, 45.72),
        "td3": (17.56, 45.34),
        "sac": (17.38, 45.87),
        "ppo": (17.78, 47.13),
    },
}

PAPER_CLAIMS = (
    ("dense beats sparse (oracle)", "dense", "sparse"),
    ("visual dense beats visual sparse", "visual-dense", "visual-sparse"),
)

PAPER_TABLE2: dict[str, dict[str, dict[str, float]]] = {
    # task -> arch -> metric, from the paper's table of classifier results; its "AUC" is PR-AUC.
    "pendulum": {"cnn": dict(accuracy=1.0, precision=1.0, recall=1.0, f1=1.0, pr_auc=1.0),
                 "tcnn": dict(accuracy=1.0, precision=1.0, recall=1.0, f1=1.0, pr_auc=1.0)},
    "reacher": {"cnn": dict(accuracy=0.738, precision=0.970, recall=0.704, f1=0.816, pr_auc=0.962),
                "tcnn": dict(accuracy=0.872, precision=0.970, recall=0.872, f1=0.918,
                             pr_auc=0.982)},
    "pusher": {"cnn": dict(accuracy=0.990, precision=0.992, recall=0.994, f1=0.993, pr_auc=1.0),
               "tcnn": dict(accuracy=0.992, precision=0.994, recall=0.994, f1=0.994, pr_auc=1.0)},
    "fetch-reach": {"cnn": dict(accuracy=0.898, precision=0.908, recall=0.982, f1=0.943,
                                pr_auc=0.976),
                    "tcnn": dict(accuracy=0.948, precision=0.966, recall=0.975, f1=0.970,
                                 pr_auc=0.989)},
}
