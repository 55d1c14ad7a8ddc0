# Formats bench-nns CSV logs (header algorithm,mode,max_dist_mm,model_points,
# queries,threads,run,build_ms,query_ms,found) as markdown tables of medians.
# Usage: awk -v what=build -f scripts/bench_nns_format.awk build_*.csv
#        awk -v what=query -f scripts/bench_nns_format.awk query_*.csv
# what=build: rows = algorithm, columns = model_points, cell = median build_ms.
# what=query: rows = algorithm/mode/max distance, columns = queries, cell = median query_ms.
BEGIN { FS = "," }
FNR == 1 { next }
{
  if (what == "build") { row = $1; col = $4; val = $8 }
  else { row = $1 " " $2 " " $3 " mm"; col = $5; val = $9 }
  key = row SUBSEP col
  n[key]++; v[key, n[key]] = val + 0
  if (!(row in seen_row)) { seen_row[row] = 1; rows[++nr] = row }
  if (!(col in seen_col)) { seen_col[col] = 1; cols[++nc] = col + 0 }
}
function median(key,    m, i, j, t, a) {
  m = n[key]
  for (i = 1; i <= m; i++) a[i] = v[key, i]
  for (i = 2; i <= m; i++) { t = a[i]; for (j = i - 1; j >= 1 && a[j] > t; j--) a[j + 1] = a[j]; a[j + 1] = t }
  if (m % 2 == 1) return a[(m + 1) / 2]
  return (a[m / 2] + a[m / 2 + 1]) / 2
}
END {
  for (i = 2; i <= nc; i++) { t = cols[i]; for (j = i - 1; j >= 1 && cols[j] > t; j--) cols[j + 1] = cols[j]; cols[j + 1] = t }
  hdr = (what == "build") ? "| algorithm |" : "| algorithm, mode, max distance |"
  sep = "|---|"
  for (c = 1; c <= nc; c++) { hdr = hdr " " cols[c] " |"; sep = sep "---:|" }
  print hdr; print sep
  for (r = 1; r <= nr; r++) {
    line = "| " rows[r] " |"
    for (c = 1; c <= nc; c++) {
      key = rows[r] SUBSEP cols[c]
      line = line ((key in n) ? sprintf(" %.1f (%d) |", median(key), n[key]) : " - |")
    }
    print line
  }
}
