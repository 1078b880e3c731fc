"""Training data: crops cut from frontier-exploration episodes, streamed or read from shards."""
