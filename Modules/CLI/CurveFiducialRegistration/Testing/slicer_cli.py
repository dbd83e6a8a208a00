#!/usr/bin/env python3
"""3D Slicer's side of a CLI module, for the tests: what Slicer checks in --xml, the command
line it builds from the module's parameter values, and how it reads the return parameters.

Written after SlicerExecutionModel's ModuleDescriptionParser and ModuleDescription, and Slicer's
vtkSlicerCLIModuleLogic, vtkMRMLMarkupsNode::WriteCLI and vtkMRMLMarkupsROINode::WriteCLI.

  slicer_cli.py check MODULE.xml
      Prints each problem Slicer (or our own rules for what Slicer shows) would have with the
      description; exits 1 if there is any.
  slicer_cli.py command EXECUTABLE VALUES.json RETURNFILE
      Prints, one per line, the command line Slicer would run for the parameter values in
      VALUES.json (see below). RETURNFILE is the --returnparameterfile Slicer would pass.
  slicer_cli.py returns FILE
      Prints the return parameters FILE holds as Slicer reads them: "name=value" lines.

VALUES.json maps parameter names to what a Slicer user sets in the module panel, in Slicer's
scene (RAS) coordinates: a file name for image, transform and file nodes; a list of [r, a, s]
control points for a point list; {"center": [r, a, s], "size": [sx, sy, sz], "axes": [[...],
[...], [...]]} for an ROI (axes: the ROI's x, y, z axes in RAS; omit for an unrotated ROI);
true/false for booleans; strings for the rest. What is not set keeps its <default>.
"""
import json
import re
import subprocess
import sys
import xml.etree.ElementTree as ET

SIMPLE_RETURN_TAGS = {"integer", "float", "double", "string", "boolean", "integer-vector", "float-vector",
                      "double-vector", "string-vector"}
# Attributes ModuleDescriptionParser accepts on each tag (any other one is an error there).
ALLOWED_ATTRIBUTES = {
    "integer": {"hidden", "multiple"}, "float": {"hidden", "multiple"}, "double": {"hidden", "multiple"},
    "string": {"hidden", "multiple"}, "boolean": {"hidden"},
    "integer-vector": set(), "float-vector": set(), "double-vector": set(), "string-vector": set(),
    "point": {"multiple", "coordinateSystem"}, "region": {"multiple", "coordinateSystem"},
    "pointfile": {"multiple", "type", "fileExtensions", "coordinateSystem"},
    "string-enumeration": {"hidden"}, "integer-enumeration": {"hidden"}, "float-enumeration": {"hidden"},
    "double-enumeration": {"hidden"},
    "file": {"multiple", "fileExtensions"}, "directory": {"multiple"},
    "transform": {"multiple", "type", "fileExtensions", "reference"},
    "image": {"multiple", "type", "fileExtensions", "hidden", "reference"},
    "geometry": {"multiple", "aggregate", "type", "fileExtensions", "reference"},
    "table": {"multiple", "reference", "hidden", "type", "fileExtensions"},
    "measurement": {"multiple", "reference", "hidden", "type", "fileExtensions"},
}
# vtkSlicerCLIModuleLogic passes these with their value every time, set or not.
ALWAYS_PASSED = {"integer", "float", "double", "string-enumeration", "integer-enumeration", "float-enumeration",
                 "double-enumeration"}
VARIABLE = re.compile(r"^[_A-Za-z][_A-Za-z0-9]*$")
INTEGER = re.compile(r"^-?[0-9]+$")  # what QString::toInt reads without returning 0


def text(node, tag):
    child = node.find(tag)
    return None if child is None or child.text is None else child.text.strip()


def parameters(root):
    for group in root.findall("parameters"):
        for p in group:
            if p.tag not in ("label", "description"):
                yield p


def long_flag(p):
    flag = text(p, "longflag")
    return None if flag is None else flag.lstrip("-")


def is_return(p):
    return text(p, "channel") == "output" and text(p, "longflag") is None and text(p, "flag") is None \
        and text(p, "index") is None


def check(xml_path):
    problems = []
    root = ET.parse(xml_path).getroot()
    if root.tag != "executable":
        return ["the root is <%s>, not <executable>" % root.tag]
    names = set()
    for p in parameters(root):
        name = text(p, "name") or long_flag(p)
        where = "<%s> %s" % (p.tag, name)
        if p.tag not in ALLOWED_ATTRIBUTES:
            problems.append("%s: not a SlicerExecutionModel parameter type" % where)
            continue
        for attribute in p.attrib:
            if attribute not in ALLOWED_ATTRIBUTES[p.tag]:
                problems.append("%s: attribute %s is not valid for the tag" % (where, attribute))
        if not name or not VARIABLE.match(name):
            problems.append("%s: the name must be letters, digits and underscores" % where)
        if name in names:
            problems.append("%s: a second parameter of that name" % where)
        names.add(name)
        if long_flag(p) is not None and not VARIABLE.match(long_flag(p)):
            problems.append("%s: the longflag must be letters, digits and underscores" % where)
        for tag in ("label", "description"):
            if not text(p, tag):
                problems.append("%s: no <%s>" % (where, tag))
        if is_return(p):
            if p.tag not in SIMPLE_RETURN_TAGS:
                problems.append("%s: an output without a flag must be of a simple type" % where)
        elif long_flag(p) is None:
            problems.append("%s: no longflag (our rule: every command-line parameter has one)" % where)
        default = text(p, "default")
        if p.tag in ALWAYS_PASSED and not is_return(p) and default is None:
            problems.append("%s: no <default>, yet Slicer passes it on every run" % where)
        numbers = [("default", default)] + [(t, text(p, "constraints/" + t)) for t in ("minimum", "maximum", "step")]
        for tag, value in numbers:
            if value is None:
                continue
            if p.tag == "integer" and not INTEGER.match(value):
                problems.append("%s: <%s>%s</%s> does not read as an integer (QString::toInt)" % (where, tag, value, tag))
            if p.tag in ("float", "double"):
                try:
                    float(value)
                except ValueError:
                    problems.append("%s: <%s>%s</%s> is not a number" % (where, tag, value, tag))
                if "e" in value.lower():
                    problems.append("%s: <%s>%s</%s> in exponent form" % (where, tag, value, tag))
        if p.find("constraints") is not None and any(text(p, "constraints/" + t) is None for t in ("minimum", "maximum", "step")):
            problems.append("%s: <constraints> without minimum, maximum and step" % where)
        if p.tag.endswith("enumeration") and default not in [e.text.strip() for e in p.findall("element")]:
            problems.append("%s: the default %s is not one of its elements" % (where, default))
        if p.tag in ("point", "region") and p.get("coordinateSystem") != "lps":
            problems.append("%s: no coordinateSystem=\"lps\"" % where)
    return problems


def cpp(value):
    """A double as std::stringstream << double prints it (six significant digits)."""
    out = "%.6g" % value
    return "0" if out == "-0" else out


def lps(ras):
    return [-ras[0], -ras[1], ras[2]]


def command(executable, values, return_file):
    root = ET.fromstring(subprocess.run([executable, "--xml"], check=True, capture_output=True, text=True).stdout)
    argv = [executable]
    if any(is_return(p) for p in parameters(root)):
        argv += ["--returnparameterfile", return_file]
    for p in parameters(root):
        if long_flag(p) is None and text(p, "flag") is None:
            continue
        flag = "--" + long_flag(p) if long_flag(p) is not None else "-" + text(p, "flag").lstrip("-")
        name = text(p, "name") or long_flag(p)
        value = values.get(name, text(p, "default"))
        in_lps = p.get("coordinateSystem") == "lps"
        if p.tag in ALWAYS_PASSED:
            argv += [flag, "" if value is None else str(value)]
        elif p.tag == "boolean":
            if value is True or value == "true":
                argv.append(flag)
        elif p.tag in ("file", "directory", "string", "integer-vector", "float-vector", "double-vector", "string-vector",
                       "image", "transform", "geometry", "table", "measurement", "pointfile"):
            if value:
                argv += [flag, str(value)]
        elif p.tag == "point":
            for point in (value or [])[: None if p.get("multiple") == "true" else 1]:
                point = lps(point) if in_lps else point
                argv += [flag, ",".join(cpp(c) for c in point)]
        elif p.tag == "region" and value:
            center = lps(value["center"]) if in_lps else value["center"]
            numbers = list(center) + [s / 2.0 for s in value["size"]]
            if value.get("axes"):
                axes = [lps(a) if in_lps else a for a in value["axes"]]
                # Row by row of the matrix whose columns are the axes.
                numbers += [axes[axis][row] for row in range(3) for axis in range(3)]
            argv += [flag, ",".join(cpp(n) for n in numbers)]
    return argv


def read_returns(path):
    """As ModuleDescription::ReadParameterFile: key up to the first '=', value after it, trimmed."""
    values = {}
    with open(path) as f:
        for line in f:
            line = line.rstrip("\n")
            if "=" not in line:
                continue
            key, value = line.split("=", 1)
            values[key.strip()] = value.strip()
    return values


def main(args):
    if len(args) == 2 and args[0] == "check":
        problems = check(args[1])
        for problem in problems:
            print(problem)
        return 1 if problems else 0
    if len(args) == 4 and args[0] == "command":
        with open(args[2]) as f:
            values = json.load(f)
        print("\n".join(command(args[1], values, args[3])))
        return 0
    if len(args) == 2 and args[0] == "returns":
        for key, value in read_returns(args[1]).items():
            print("%s=%s" % (key, value))
        return 0
    print(__doc__, file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
