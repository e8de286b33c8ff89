"""The MBRL loop (thesis §2.3, Algorithm 1), its sample set and the real-time runner.

Public API::

    from trmbrl.learning import learn, LoopConfig, TrialLog, Dataset, RealTimeRunner, ahead_job
"""

from trmbrl.learning.dataset import Dataset
from trmbrl.learning.loop import LearningResult, LoopConfig, TrialLog, default_fit, learn, run_trial
from trmbrl.learning.realtime import RealTimeLog, RealTimeRunner, ahead_job

__all__ = ["Dataset", "LearningResult", "LoopConfig", "RealTimeLog", "RealTimeRunner",
           "TrialLog", "ahead_job", "default_fit", "learn", "run_trial"]
