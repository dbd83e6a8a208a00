#!/usr/bin/env bash
# The DICOM fuzzer's seeds in every transfer syntax GDCM decodes, made from a checked-in phantom
# slice by GDCM's gdcmconv and dcmtk's tools: make-codec-seeds.sh <phantom slice> <directory>.
# Made at build time (never committed): the tools are Debian's (scripts/setup.sh installs them).
set -euo pipefail
in=$1
out=$2
for tool in gdcmconv dcmcjpeg dcmcjpls dcmcrle dcmconv; do
  command -v "$tool" >/dev/null || { echo "make-codec-seeds: $tool is missing (Debian: libgdcm-tools, dcmtk; scripts/setup.sh)" >&2; exit 1; }
done
rm -rf "$out"
mkdir -p "$out"
while read -r name command; do
  # shellcheck disable=SC2086 # the options are words
  $command "$in" "$out/$name.dcm" >/dev/null 2>&1 || { echo "make-codec-seeds: $command failed on $in" >&2; exit 1; }
done <<'LIST'
jpeg-baseline dcmcjpeg +eb
jpeg-extended dcmcjpeg +ee
jpeg-lossless-14 dcmcjpeg +el
jpeg-lossless-sv1 gdcmconv --jpeg
jpegls-lossless dcmcjpls
jpegls-near-lossless gdcmconv --jpegls --lossy -e 2
j2k-lossless gdcmconv --j2k
j2k-lossy gdcmconv --j2k --lossy -r 10
rle dcmcrle
big-endian dcmconv +tb
deflated dcmconv +td
LIST
