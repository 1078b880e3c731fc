"""BoxMap's offline data pipeline: pre-built training crops as compressed shards.

Commands (``python -m data_pipeline`` lists them)::

    python -m data_pipeline.build --split train --plans 400 --out DIR   # explore plans, write shards
    python -m data_pipeline.stats DIR [--json]                          # counts, shares, checksums

The shard format and its reader, :class:`boxmap.data.shards.ShardDataset`, live in
:mod:`boxmap.data.shards`; training reads a folder with ``python -m boxmap.train data.shards=DIR``.
"""
