"""``python -m pcontrol.robots [DIRECTORY]``: regenerate the generated bundled robot files."""

import sys

from .bundled import write_bundled

if __name__ == "__main__":
    for path in write_bundled(sys.argv[1] if len(sys.argv) > 1 else "urdf"):
        print(path)
