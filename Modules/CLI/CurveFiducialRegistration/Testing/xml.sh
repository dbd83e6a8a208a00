#!/bin/bash
# --xml is well-formed SlicerExecutionModel XML that Slicer reads as we mean it (slicer_cli.py
# check: SlicerExecutionModel's parser rules, integers Slicer reads with QString::toInt, defaults
# for what Slicer always passes), and its flags are exactly the parser's.
. "$(dirname "$0")/common.sh"
SLICER_CLI="$(dirname "$0")/slicer_cli.py"
for exe in "$REG" "$PHANTOM"; do
  name=$(basename "$exe")
  "$exe" --xml >"$WORK/$name.xml" || fail "$name --xml exited $?"
  xmllint --noout "$WORK/$name.xml" || fail "$name --xml is not well-formed XML"
  [ "$(xmllint --xpath 'name(/*)' "$WORK/$name.xml")" = executable ] || fail "$name: the root is not <executable>"
  for tag in title description version category; do
    [ -n "$(xmllint --xpath "string(/executable/$tag)" "$WORK/$name.xml")" ] || fail "$name: no <$tag>"
  done
  python3 "$SLICER_CLI" check "$WORK/$name.xml" >"$WORK/problems" || { fail "$name: Slicer would misread the XML"; cat "$WORK/problems"; }
  [ "$(xmllint --xpath 'count(//parameters/*[(self::image or self::transform or self::file) and not(channel)])' "$WORK/$name.xml")" -eq 0 ] ||
    fail "$name: a file parameter without a channel"
  # Flags in the XML against flags in --help (the parser's own listing).
  xmllint --xpath '//parameters/*/longflag/text()' "$WORK/$name.xml" | tr ' ' '\n' | sed '/^$/d' | sort >"$WORK/xml-flags"
  "$exe" --help | grep -oE -- '--[A-Za-z]+' | grep -vE -- '^--(help|xml|version|returnparameterfile)$' | sort -u >"$WORK/help-flags"
  if ! diff "$WORK/xml-flags" "$WORK/help-flags" >"$WORK/diff"; then
    fail "$name: the XML and --help list different flags"
    cat "$WORK/diff"
  fi
  count=$(xmllint --xpath 'count(//parameters/*[longflag])' "$WORK/$name.xml")
  [ "$count" -eq "$(wc -l <"$WORK/xml-flags")" ] || fail "$name: a parameter without a longflag"
  # Every XML parameter, given a value of its XML type, is accepted by the parser.
  for i in $(seq 1 "$count"); do
    node="(//parameters/*[longflag])[$i]"
    tag=$(xmllint --xpath "name($node)" "$WORK/$name.xml")
    flag=$(xmllint --xpath "string($node/longflag)" "$WORK/$name.xml")
    case "$tag" in
      boolean) args=("$flag") ;;
      integer) args=("$flag" 3) ;;
      float) args=("$flag" 0.5) ;;
      point) args=("$flag" "1,2,3") ;;
      region) args=("$flag" "0,0,0,10,10,10,0,-1,0,1,0,0,0,0,1") ;;
      float-vector) args=("$flag" "1,2,3") ;;
      string-enumeration) args=("$flag" "$(xmllint --xpath "string($node/element[last()])" "$WORK/$name.xml")") ;;
      image | transform | file | directory | string) args=("$flag" "some/path") ;;
      *) fail "$name: unexpected parameter type <$tag>"; continue ;;
    esac
    "$exe" "${args[@]}" --help >/dev/null 2>"$WORK/stderr" || { fail "$name rejects its XML parameter <$tag> ${args[*]}"; cat "$WORK/stderr"; }
    if [ "$tag" = point ] || [ "$tag" = region ]; then
      [ "$(xmllint --xpath "string($node/@coordinateSystem)" "$WORK/$name.xml")" = lps ] || fail "$name: $flag has no coordinateSystem=\"lps\""
    fi
    if [ "$tag" = string-enumeration ]; then
      default=$(xmllint --xpath "string($node/default)" "$WORK/$name.xml")
      xmllint --xpath "$node/element/text()" "$WORK/$name.xml" | grep -qx -- "$default" ||
        [ "$(xmllint --xpath "count($node/element[text()='$default'])" "$WORK/$name.xml")" -eq 1 ] ||
        fail "$name: $flag's default $default is not one of its elements"
    fi
  done
  # And the parser refuses what the XML does not have.
  "$exe" --noSuchFlag 1 --help >/dev/null 2>&1
  [ $? -eq 2 ] || fail "$name accepts a flag the XML does not list"
  echo "ok   $name: $count parameters, XML and parser agree"
done
grep -q 'coordinateSystem="lps"' "$WORK/CurveFiducialRegistration.xml" || fail "no LPS point parameter"
finish
