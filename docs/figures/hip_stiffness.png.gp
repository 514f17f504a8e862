# sprawl-sim figure 'hip_stiffness' of study 'hip_stiffness' (results: out/hip_stiffness/results.json)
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
0.175 0.3852598905
0.2 0.3776528446
0.225 0.3749383874
EOD

# mean over the ok runs of each design point
# columns: hip.stiffness[N*m/rad] mean_speed min_speed max_speed ok_runs runs all_period1(1/0/-1)
$series0 << EOD
0.175 0.3852598905 0.3765872833 0.3903390324 3 3 0
0.2 0.3776528446 0.375817097 0.3789717723 3 3 0
0.225 0.3749383874 0.3747841954 0.3750342816 3 3 0
0.25 0.3584010766 0.3584002003 0.3584018834 3 3 1
EOD

# runs with status 'unstable', at their speed (0 if none was recorded)
# columns: x speed_shown speed_recorded series
$unstable << EOD
0.05 0.02471348308 0.02471348308 0 # unstable
0.075 0.03605840982 0.03605840982 0 # unstable
0.1 0.04221906368 0.04221906368 0 # unstable
0.125 0.04443028342 0.04443028342 0 # unstable
0.15 0.03004042935 0.03004042935 0 # unstable
0.05 0.02471177109 0.02471177109 0 # unstable
0.075 0.03605840982 0.03605840982 0 # unstable
0.1 0.04207086289 0.04207086289 0 # unstable
0.125 0.04456515896 0.04456515896 0 # unstable
0.15 0.03004048188 0.03004048188 0 # unstable
0.05 0.02471177109 0.02471177109 0 # unstable
0.075 0.03605840982 0.03605840982 0 # unstable
0.1 0.04198224951 0.04198224951 0 # unstable
0.125 0.04450207117 0.04450207117 0 # unstable
0.15 0.03004048202 0.03004048202 0 # unstable
EOD

# the design point with the highest mean speed over its ok runs
# columns: x mean_speed
$maximum << EOD
0.175 0.3852598905
EOD

set title "Fig. 6: speed vs hip stiffness - study 'hip_stiffness' (27 runs, 15 not ok)\nup to 3 runs per point; line: mean of the ok runs, bars: their min to max"
set xlabel "hip stiffness [N*m/rad]   (hip.stiffness)"
set ylabel "speed [m/s]"
set grid lc rgb '#dddddd' lw 1
set offsets graph 0.04, graph 0.04, graph 0.08, graph 0.08
set xzeroaxis lt -1 lc rgb '#999999'
set label 2 "max 0.385 m/s at 0.175 N*m/rad" at first 0.175, first 0.3852598905 offset -2.2,1.4 right front font ',12'
set key at screen 0.5, screen 0.015 center bottom horizontal maxcols 2 box opaque spacing 1.2 width 2
set bmargin 7.5
plot $series0 using 1:2:3:4 with yerrorlines lw 2 pt 7 ps 1.2 lc rgb '#1f77b4' title "mean speed, ok runs", \
     $not_period1 using 1:2 with points pt 12 ps 2.4 lw 1.5 lc rgb '#444444' title 'not period-1', \
     $unstable using 1:2 with points pt 2 ps 1.8 lw 2.5 lc rgb '#d62728' title 'unstable run (0: no speed)', \
     $maximum using 1:2 with points pt 6 ps 3.5 lw 2.5 lc rgb '#000000' title 'maximum'
unset output
