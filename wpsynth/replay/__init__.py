"""Replaying and showing motions: the MuJoCo physics replay (model, contacts and criteria, the
replay itself, videos) and the report-style figures.
"""

from .criteria import Criterion, ReplayTrace, StoredContacts, infer_contacts
from .mjcf import SimModel, SimulationParameters, build_sim_model, mjcf_from_biped, set_state
from .replay import ReplayReport, check_samples, replay, run_samples, select_runs, video_paths
from .video import save_video

__all__ = [
    "Criterion",
    "ReplayReport",
    "ReplayTrace",
    "SimModel",
    "SimulationParameters",
    "StoredContacts",
    "build_sim_model",
    "check_samples",
    "infer_contacts",
    "mjcf_from_biped",
    "replay",
    "run_samples",
    "save_video",
    "select_runs",
    "set_state",
    "video_paths",
]
