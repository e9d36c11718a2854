"""The independent xacro expander of tests/model/urdf_vendor.rs: ROS's own xacro (the
PyPI package `xacro`) driven by xacrodoc, which supplies `$(find)` without ROS.

    python xacro_oracle.py FILE OUT [--package NAME=DIR]... [NAME:=VALUE]...

Writes the expanded URDF to OUT. xacrodoc reads the text itself, so relative
includes resolve from the working folder: the test runs this from FILE's folder.
Packages are the ones given (no search: both expanders get the same folders).
"""
import sys

from xacrodoc import XacroDoc, packages


def main(argv):
    path, out = argv[1], argv[2]
    folders, args = {}, {}
    for item in argv[3:]:
        if item.startswith("--package="):
            name, folder = item[len("--package="):].split("=", 1)
            folders[name] = folder
        else:
            name, value = item.split(":=", 1)
            args[name] = value
    packages.update_package_cache(folders)
    doc = XacroDoc.from_file(path, walk_up=False, subargs=args, resolve_packages=False)
    with open(out, "w") as f:
        # The document as xacro expanded it (asset paths left as written).
        f.write(doc.dom.toprettyxml(indent="  "))


if __name__ == "__main__":
    main(sys.argv)
