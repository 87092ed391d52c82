"""A synthetic confirmatory results.json (fabricated numbers, for the tests only).

Every group of seeds is ``base * 10 ** (spread * k)`` for the k-th seed (k = 0..9), so shifts and
intervals are known by hand: two groups with the same spread 0.004 differ by log10(r) + 0.004
(i - j), the Hodges-Lehmann shift is log10(r) and its 95 % interval (c = 23: D_24 .. D_77)
log10(r) +- 0.012 (D_24 is the 24th smallest: i - j = -3).
"""
import copy
import math

import yaml

from cooa_study.confirmatory import default_protocol_path

SEEDS = list(range(101, 111))
MASS_SEEDS = list(range(201, 206))
CONTROLLERS = ["nn_pipd", "nn_pid", "elnn_pid", "pid"]
TUNERS = ["coot", "cmaes"]
SCENARIOS = ["train_ic1", "train_ic2", "initial_condition", "disturbance", "mass_change", "all",
             "loop_delay", "loop_late", "loop_jitter"]
INF = math.inf
NARROW, WIDE = 0.004, 0.1

# (endpoint) -> {controller: base}; the spread is NARROW unless listed in WIDE_ENDPOINTS.
COOT = {
    "training": {"nn_pipd": 1e-5, "nn_pid": 2e-5, "elnn_pid": 4e-5, "pid": 1e-5},
    "initial_condition": {"nn_pipd": 1e-5, "nn_pid": 3e-5, "elnn_pid": 1e-5, "pid": INF},
    "disturbance": {"nn_pipd": 1e-3, "nn_pid": 1e-3, "elnn_pid": 1e-3, "pid": 1e-3},
    "mass_change": {"nn_pipd": 1e-7, "nn_pid": 4e-7, "elnn_pid": 2e-7, "pid": 1e-7},
    "all": {"nn_pipd": 1e-3, "nn_pid": 2e-3, "elnn_pid": 5e-4, "pid": 1e-3},
    "loop_delay": {"nn_pipd": 1e-5, "nn_pid": 1e-5, "elnn_pid": 1e-5, "pid": 2e-5},
    "loop_late": {"nn_pipd": 1e-5, "nn_pid": 1e-5, "elnn_pid": 1e-5, "pid": 1e-5},
    "loop_jitter": {"nn_pipd": 2e-5, "nn_pid": 2e-5, "elnn_pid": 2e-5, "pid": 1e-5},
}
WIDE_ENDPOINTS = {"disturbance"}
CMAES_TRAINING = {"nn_pipd": 4e-5, "nn_pid": 2e-5, "elnn_pid": 1e-5, "pid": 5e-6}
MASS_TRAINING = {"nn_pipd": 2e-5, "nn_pid": 1e-5, "elnn_pid": 4e-5, "pid": 1e-5}
LIMIT_T0 = 0.5   # pid's diverged initial_condition episodes cross max_velocity at 0.5 + 0.01 k


def base_of(controller, tuner, endpoint, arm="default"):
    if endpoint == "training":
        if arm != "default":
            return MASS_TRAINING[controller]
        return (COOT if tuner == "coot" else {"training": CMAES_TRAINING})["training"][controller]
    return COOT[endpoint][controller]


def value(controller, tuner, endpoint, k, arm="default"):
    b = base_of(controller, tuner, endpoint, arm)
    s = WIDE if endpoint in WIDE_ENDPOINTS else NARROW
    return b * 10 ** (s * k)


def protocol_config():
    return yaml.safe_load(default_protocol_path().read_text())


def episode(controller, tuner, scenario, k, arm="default"):
    if scenario in ("train_ic1", "train_ic2"):
        v = value(controller, tuner, "training", k, arm) / 2
    else:
        v = value(controller, tuner, scenario, k, arm)
    div = math.isinf(v)
    over = div
    return {"scenario": scenario, "itse": 1.0 if div else v, "cost": None if div else v,
            "sign_changes": 10, "diverged": div, "steps": 500 + k if div else 10000,
            "peak_velocity": [150.0, 300.0, 1000.0] if div else [1.0 + k, 2.0, 3.0],
            "peak_torque": [200.0, 200.0, 200.0] if div else [10.0, 20.0, 30.0 + k],
            "saturated_share": [0.5, 0.5, 0.5] if div else [0.0, 0.0, 0.0],
            "max_velocity": 100.0, "over_limit": over,
            "limit_time": LIMIT_T0 + 0.01 * k if over else None,
            "limit_joint": "joint3" if over else None,
            "max_abs_error": [0.1, 0.1, 0.1], "rise_time": [0.01, 0.01, 0.01],
            "overshoot": [1.0, 1.0, 1.0], "settling_time": [0.1, 0.1, 0.1]}


def run(controller, tuner, seed, k, arm="default"):
    share = 0.15 if (controller, tuner, k, arm) == ("pid", "cmaes", 0, "default") else 0.025
    key = f"{controller}_{tuner}_seed{seed}" + ("" if arm == "default" else f"_{arm}")
    return {"key": key, "controller": controller, "tuner": tuner, "seed": seed, "arm": arm,
            "training_cost": value(controller, tuner, "training", k, arm), "nfev": 50000,
            "wall_s": 100.0 + k, "x": [1.0, 2.0], "gains_file": f"gains/{key}.yaml",
            "bound_hits": {"n_arbitrary": 3, "share_arbitrary": share},
            "tuner_info": {"restarts": 2, "generations": 1563} if tuner == "cmaes" else {},
            "episodes": {s: episode(controller, tuner, s, k, arm) for s in SCENARIOS}}


def synthetic_confirmatory(mass=True):
    runs = [run(c, t, s, k) for t in TUNERS for c in CONTROLLERS for k, s in enumerate(SEEDS)]
    if mass:
        runs += [run(c, "coot", s, k, "1kg") for c in CONTROLLERS
                 for k, s in enumerate(MASS_SEEDS)]
    return {"format": "cooa_study/confirmatory/1",
            "protocol": {"path": "docs/study/protocol.md", "sha256": "0" * 64,
                         "commit": "abc1234", "config": protocol_config()},
            "study": {"started": "2027-01-01 00:00 UTC", "machine": "test machine",
                      "wall_s": {"tune": 7200.0, "evaluate": 60.0, "total": 7300.0},
                      "episode_end": "divergence",
                      "deviations": ["synthetic deviation: nothing happened"]},
            "runs": runs}


def damaged(doc, path, value):
    """A copy of ``doc`` with the field at ``path`` (a list of keys) set to ``value`` (or
    deleted when ``value`` is ``KeyError``).
    """
    d = copy.deepcopy(doc)
    cur = d
    for key in path[:-1]:
        cur = cur[key]
    if value is KeyError:
        del cur[path[-1]]
    else:
        cur[path[-1]] = value
    return d
