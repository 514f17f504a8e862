# sprawl-sim figure 'hip_stiffness' of study 'hip_stiffness_paper_damping' (results: out/pd_hip_stiffness/results.json)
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
0.175 0.4040000517
0.2 0.3527669473
0.225 0.3885743498
0.25 0.3692984177
EOD

# mean over the ok runs of each design point
# columns: hip.stiffness[N*m/rad] mean_speed min_speed max_speed ok_runs runs all_period1(1/0/-1)
$series0 << EOD
0.175 0.4040000517 0.4026987339 0.4057507624 3 3 0
0.2 0.3527669473 0.3526163125 0.3530666847 3 3 0
0.225 0.3885743498 0.3883580658 0.3888671055 3 3 0
0.25 0.3692984177 0.3692727897 0.3693113392 3 3 0
EOD

# runs with status 'unstable', at their speed (0 if none was recorded)
# columns: x speed_shown speed_recorded series
$unstable << EOD
0.05 0.02911981626 0.02911981626 0 # unstable
0.075 0.03755658652 0.03755658652 0 # unstable
0.1 0.04218096969 0.04218096969 0 # unstable
0.125 0.04207760798 0.04207760798 0 # unstable
0.15 0.02851426606 0.02851426606 0 # unstable
0.05 0.02437823364 0.02437823364 0 # unstable
0.075 0.03755697835 0.03755697835 0 # unstable
0.1 0.04237120622 0.04237120622 0 # unstable
0.125 0.04261494007 0.04261494007 0 # unstable
0.15 0.02851866779 0.02851866779 0 # unstable
0.05 0.02914483487 0.02914483487 0 # unstable
0.075 0.03755638204 0.03755638204 0 # unstable
0.1 0.04233158474 0.04233158474 0 # unstable
0.125 0.04192153161 0.04192153161 0 # unstable
0.15 0.02851866778 0.02851866778 0 # unstable
EOD

# the design point with the highest mean speed over its ok runs
# columns: x mean_speed
$maximum << EOD
0.175 0.4040000517
EOD

set title "Fig. 6: speed vs hip stiffness - study 'hip_stiffness_paper_damping' (27 runs, 15 not ok)\nup to 3 runs per point; line: mean of the ok runs, bars: their min to max"
set xlabel "hip stiffness [N*m/rad]   (hip.stiffness)"
set ylabel "speed [m/s]"
set grid lc rgb '#dddddd' lw 1
set offsets graph 0.04, graph 0.04, graph 0.08, graph 0.08
set xzeroaxis lt -1 lc rgb '#999999'
set label 2 "max 0.404 m/s at 0.175 N*m/rad" at first 0.175, first 0.4040000517 offset -2.2,1.4 right front font ',12'
set key at screen 0.5, screen 0.015 center bottom horizontal maxcols 2 box opaque spacing 1.2 width 2
set bmargin 7.5
plot $series0 using 1:2:3:4 with yerrorlines lw 2 pt 7 ps 1.2 lc rgb '#1f77b4' title "mean speed, ok runs", \
     $not_period1 using 1:2 with points pt 12 ps 2.4 lw 1.5 lc rgb '#444444' title 'not period-1', \
     $unstable using 1:2 with points pt 2 ps 1.8 lw 2.5 lc rgb '#d62728' title 'unstable run (0: no speed)', \
     $maximum using 1:2 with points pt 6 ps 3.5 lw 2.5 lc rgb '#000000' title 'maximum'
unset output
