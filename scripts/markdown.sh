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

# An experiment's wall time from its run files in directory $1: the first created to the
# last written ("12 min 5 s"); a file whose creation time the file system does not keep
# counts from its last write.
span() {
    find "$1" -name '*.mcap' -exec stat -c '%W %Y' {} + |
        awk 'NR == 1 { lo = ($1 > 0 ? $1 : $2); hi = $2 }
             { b = ($1 > 0 ? $1 : $2); if (b < lo) lo = b; if ($2 > hi) hi = $2 }
             END { printf "%d min %d s", (hi - lo) / 60, (hi - lo) % 60 }'
}
