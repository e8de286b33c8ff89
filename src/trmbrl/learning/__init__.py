"""The MBRL loop (thesis §2.3, Algorithm 1), its tasks, samples and the real-time runner.

Public API::

    from trmbrl.learning import Task, Phase, LoopConfig, learn, TrialLog, Dataset
    from trmbrl.learning import RealTimeRunner
"""

from trmbrl.learning.config import LoopConfig
from trmbrl.learning.dataset import Dataset
from trmbrl.learning.loop import LearningResult, TrialLog, default_fit, learn, run_trial
from trmbrl.learning.realtime import RealTimeLog, RealTimeRunner, ahead_job
from trmbrl.learning.step import ControlStep, Observation, Plan
from trmbrl.learning.task import Phase, Task

__all__ = ["ControlStep", "Dataset", "LearningResult", "LoopConfig", "Observation", "Phase",
           "Plan", "RealTimeLog", "RealTimeRunner", "Task", "TrialLog", "ahead_job",
           "default_fit", "learn", "run_trial"]
