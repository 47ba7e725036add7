# Sourced by the scripts that copy sections of reports into docs/findings.md.

# A markdown section of a report: from the line starting with $2 up to the next heading of
# the same level (exclusive), its headings one level down (they sit under the page's own
# sections). Pipe through `sed 's/^#/##/'` for each level further down.
section() {
    awk -v start="$2" '
        index($0, start) == 1 { on = 1; level = index($0, " "); print "#" $0; next }
        on && /^#/ { l = index($0, " "); if (l <= level) exit; print "#" $0; next }
        on { print }' "$1"
}
