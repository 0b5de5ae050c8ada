"""Campaigns: a table of scenes built from a YAML config, the batches that run it, the per-scene
records they write, and the table aggregated from those records.

One stage per module, no Snakemake anywhere (the workflow's rules call these through
``workflow/scripts/``):

* :mod:`.config` -- one meaning of a config: files merged, schema defaults, JSON schema;
* :mod:`.grid` -- grids expanded to the scene table, canonical scene identifiers;
* :mod:`.batches` -- cheap scenes grouped into batches with stable keys, by a cost estimate;
* :mod:`.records` -- per-scene records: physics part, checksum, provenance; validated reads,
  damaged records moved aside;
* :mod:`.execute` -- running one scene, one batch, one trajectory;
* :mod:`.aggregate` -- campaign.csv and profiles.csv from the records;
* :mod:`.budget` -- the CPU estimate before a start (refused above ``confirm_cpu_hours``), and
  the status while it runs;
* :mod:`.cli` -- ``python -m analysis.campaign CONFIG [--csv | --aggregate [RESULTS] | --status [RESULTS]]``.
"""

from ..io import write_csv_atomic, write_json_atomic, write_text_atomic  # noqa: F401  (re-exported)
from .aggregate import RESULT_COLUMNS, aggregate, result_path, summary_line  # noqa: F401
from .budget import BudgetError, check_budget, cpu_estimate, duration_text, status_line  # noqa: F401
from .batches import Batch, batch_resources, calibration, estimate_seconds, plan_batches  # noqa: F401
from .config import (SCHEMA, ConfigError, check_schema, load_schema, read_config_file,  # noqa: F401
                     resolve_config, resolve_data)
from .config import merge as merge_config  # noqa: F401
from .execute import execute_scene, execute_trajectory, git_revision, redirect_output, run_batch  # noqa: F401
from .grid import (COLUMNS, LAMMPS_COLUMNS, REFERENCE_COLUMNS, Campaign, Row, load_campaign,  # noqa: F401
                   map_slice_id, scene_id)
from .records import (attempt_token, batch_token, check_campaign, failure_history,  # noqa: F401
                      inspect_record, physics_checksum, quarantine, read_result)
