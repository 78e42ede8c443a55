"""The docs builder: the pages, tables, numbers in prose and figures of ``README.md`` and
``docs/`` that come from ``docs/results/``. ``python -m psph.studies.pages`` regenerates
them, ``--check`` lists what differs (:mod:`.build`); one module a page."""
