"""``python -m data_pipeline``: list the commands."""

import sys

COMMANDS = {
    "build": "explore a split's plans and write compressed shards + manifest.json",
    "stats": "print a shard folder's counts and input shares; verify its checksums",
}


def main() -> int:
    print("usage: python -m data_pipeline.<command> [--help]\n\ncommands:")
    for name, what in COMMANDS.items():
        print(f"  {name:<8}{what}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
