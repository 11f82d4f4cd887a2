"""Reports: accuracy, stability and model studies, with the tables and figures of ``docs/``."""
