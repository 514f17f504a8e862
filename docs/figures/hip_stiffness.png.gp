# sprawl-sim figure 'hip_stiffness' of study 'hip_stiffness' (results: /tmp/studies/hip_stiffness/results.json)
# Written by `sprawl plot`; restyle by editing this file and running `gnuplot <this file>` in its folder.
# The data below is also in hip_stiffness.png.dat (plain tables, one gnuplot index per block).
set encoding utf8
if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {
  set terminal pngcairo size 1000,684 noenhanced font 'Sans,12' linewidth 1.3 background rgb 'white'
} else {
  set terminal png size 1000,684 noenhanced font 'Sans,12' linewidth 1.3 background rgb 'white'
}
set output "hip_stiffness.png"

# design points whose ok runs are not all period-1
# columns: x mean_speed
$not_period1 << EOD
0.05 0.2564243016
0.075 0.2681175905
0.1 0.2688247998
0.125 0.2506324596
0.15 0.2263486653
0.225 0.1948055288
0.25 0.1863564351
EOD

# mean over the ok runs of each design point
# columns: hip.stiffness[N*m/rad] mean_speed min_speed max_speed ok_runs runs all_period1(1/0/-1)
$series0 << EOD
0.05 0.2564243016 0.2551398867 0.2584011378 3 3 0
0.075 0.2681175905 0.2678466968 0.2686489592 3 3 0
0.1 0.2688247998 0.2687676247 0.2688745302 3 3 0
0.125 0.2506324596 0.2504843311 0.2507695807 3 3 0
0.15 0.2263486653 0.2262381962 0.2265359003 3 3 0
0.175 0.2112696735 0.2112452077 0.2112907001 3 3 1
0.2 0.2048345738 0.2046673119 0.2049464369 3 3 1
0.225 0.1948055288 0.1945216126 0.1949676289 3 3 0
0.25 0.1863564351 0.1862446444 0.1865525532 3 3 0
EOD

# the design point with the highest mean speed over its ok runs
# columns: x mean_speed
$maximum << EOD
0.1 0.2688247998
EOD

set title "Fig. 6: speed vs hip stiffness - study 'hip_stiffness' (27 runs, 0 not ok)\nup to 3 runs per point; line: mean of the ok runs, bars: their min to max"
set xlabel "hip stiffness [N*m/rad]   (hip.stiffness)"
set ylabel "speed [m/s]"
set grid lc rgb '#dddddd' lw 1
set offsets graph 0.04, graph 0.04, graph 0.08, graph 0.08
set xzeroaxis lt -1 lc rgb '#999999'
set label 2 "max 0.269 m/s at 0.1 N*m/rad" at first 0.1, first 0.2688247998 offset 2.2,1.4 left front font ',12'
set key at screen 0.5, screen 0.015 center bottom horizontal maxcols 2 box opaque spacing 1.2 width 2
set bmargin 7.5
plot $series0 using 1:2:3:4 with yerrorlines lw 2 pt 7 ps 1.2 lc rgb '#1f77b4' title "mean speed, ok runs", \
     $not_period1 using 1:2 with points pt 12 ps 2.4 lw 1.5 lc rgb '#444444' title 'not period-1', \
     $maximum using 1:2 with points pt 6 ps 3.5 lw 2.5 lc rgb '#000000' title 'maximum'
unset output
