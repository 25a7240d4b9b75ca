"""Studies at scale (docs/studies.md): many scenarios from one study file, run on all local
cores or a Dask cluster, one table of results, resumable."""

from .metrics import METRICS
from .pool import Pool
from .runner import run_study
from .spec import Study, StudyError, load_study
from .store import is_study_folder

__all__ = ["METRICS", "Pool", "Study", "StudyError", "load_study", "run_study", "is_study_folder"]
