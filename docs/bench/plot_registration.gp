# Pictures of bench_registration's one run, from bench_registration --dat registration.dat
# (one line per method; data block 0 = all points, block 1 = reduced points).
# Run in docs/bench/:  gnuplot plot_registration.gp
# Writes registration_time_per_pair.png (ms per pair by method) and
# registration_error_vs_time.png (mean translation error vs ms per pair, one point per method).
set terminal pngcairo size 1400,1500 font "DejaVu Sans,11"
set datafile separator whitespace
# Method names are long: one panel per row, a fixed left margin for them, cut at 72 characters.
label(s) = strlen(s) > 72 ? substr(s, 1, 70) . "…" : s

set output "registration_time_per_pair.png"
set multiplot layout 2,1 title "bench\\_registration: mean time per scan pair (ms, log scale), corridor, 31 pairs, one run"
set style fill solid 0.7 border -1
set logscale x
set grid xtics mxtics
set xlabel "ms per pair"
set ytics font ",9"
set yrange [*:*] reverse
set offsets 0, 0, 0.8, 0.8
set boxwidth 0.7
unset key
set lmargin at screen 0.45
set title "all points"
plot "registration.dat" index 0 using (0):1:(0):3:($1-0.35):($1+0.35):ytic(label(stringcolumn(8))) with boxxyerror lc rgb "#3b75af", \
     "" index 0 using 3:1:(sprintf(" %.0f", $3)) with labels left font ",8"
set title "reduced points (voxel 0.1 m)"
plot "registration.dat" index 1 using (0):1:(0):3:($1-0.35):($1+0.35):ytic(label(stringcolumn(8))) with boxxyerror lc rgb "#4f9a5d", \
     "" index 1 using 3:1:(sprintf(" %.0f", $3)) with labels left font ",8"
unset multiplot

set output "registration_error_vs_time.png"
reset
set terminal pngcairo size 1500,900 font "DejaVu Sans,11"
set multiplot layout 1,2 title "bench\\_registration: mean translation error vs time per pair, one point per method"
set logscale x
set grid
set xlabel "ms per pair (log scale)"
set logscale y
set ylabel "translation error, mean over the pairs (cm, log scale)"
unset key
set title "all points"
plot "registration.dat" index 0 using 3:4 with points pt 7 ps 1.5 lc rgb "#3b75af", \
     "" index 0 using 3:4:(stringcolumn(7)) with labels offset 0.8,0.5 left font ",8" rotate by 20
set title "reduced points"
plot "registration.dat" index 1 using 3:4 with points pt 7 ps 1.5 lc rgb "#4f9a5d", \
     "" index 1 using 3:4:(stringcolumn(7)) with labels offset 0.8,0.5 left font ",8" rotate by 20
unset multiplot
