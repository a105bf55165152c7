# Time per scan pair by method, from bench_registration --dat registration.dat.
# Run in docs/bench/:  gnuplot plot_registration.gp   (writes registration_time_per_pair.png)
# Columns follow the method order of the default run (see the "# columns:" line of the data).
set terminal pngcairo size 1600,700 font "DejaVu Sans,11"
set output "registration_time_per_pair.png"
set multiplot layout 1,2 title "bench\\_registration: time per scan pair (ms, log scale), corridor, 31 pairs of 43440-point scans"
set logscale y
set grid ytics mytics xtics
set xlabel "pair (source scan index)"
set ylabel "ms per pair (median of runs)"
set key outside bottom center horizontal maxrows 5 font ",9"
set yrange [20:20000]
set title "all points (artefacts removed)"
plot "registration.dat" using 1:7 with linespoints lw 3 pt 7 ps 0.6 title "ours (default): forest, cached", \
     "" using 1:6 with linespoints lw 2 pt 6 ps 0.6 title "ours: single tree, cached", \
     "" using 1:3 with linespoints lw 2 pt 5 ps 0.6 title "ours: forest, plain descent (paper)", \
     "" using 1:2 with linespoints lw 2 pt 4 ps 0.6 title "ours: single tree, plain descent (paper)", \
     "" using 1:5 with linespoints lw 1 pt 2 title "ours: exact forest", \
     "" using 1:9 with linespoints lw 1 pt 3 title "ours: forest + exact refinement", \
     "" using 1:11 with linespoints lw 2 pt 9 title "pcl ICP, FLANN, 0.15 -> 0.05 m", \
     "" using 1:12 with linespoints lw 2 pt 11 title "pcl ICP + our ApproximateKdTree", \
     "" using 1:13 with linespoints lw 1 pt 13 title "pcl ICP, FLANN, 0.25 m", \
     "" using 1:14 with linespoints lw 1 pt 15 title "pcl GICP, 0.25 m"
set title "reduced points (label-preserving voxel 0.1 m)"
set yrange [5:5000]
plot "registration.dat" using 1:20 with linespoints lw 3 pt 7 ps 0.6 title "ours (default): forest, cached", \
     "" using 1:19 with linespoints lw 2 pt 6 ps 0.6 title "ours: single tree, cached", \
     "" using 1:16 with linespoints lw 2 pt 5 ps 0.6 title "ours: forest, plain descent (paper)", \
     "" using 1:15 with linespoints lw 2 pt 4 ps 0.6 title "ours: single tree, plain descent (paper)", \
     "" using 1:18 with linespoints lw 1 pt 2 title "ours: exact forest", \
     "" using 1:21 with linespoints lw 2 pt 9 title "pcl ICP, FLANN, 0.15 -> 0.05 m", \
     "" using 1:22 with linespoints lw 2 pt 11 title "pcl ICP + our ApproximateKdTree", \
     "" using 1:23 with linespoints lw 1 pt 13 title "pcl ICP, FLANN, 0.25 m", \
     "" using 1:24 with linespoints lw 1 pt 15 title "pcl GICP, 0.25 m"
unset multiplot
