# sprawl-sim figure 'stride_period' of study 'stride_period_paper_damping' (results: out/pd_sp/results.json)
# Written by `sprawl plot`; restyle by editing this file and running `gnuplot <this file>` in its folder.
# The data below is also in stride_period.png.dat (plain tables, one gnuplot index per block).
set encoding utf8
if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {
  set terminal pngcairo size 1000,684 noenhanced font 'Sans,12' linewidth 1.3 background rgb 'white'
} else {
  set terminal png size 1000,684 noenhanced font 'Sans,12' linewidth 1.3 background rgb 'white'
}
set output "stride_period.png"

# design points whose ok runs are not all period-1
# columns: x mean_speed
$not_period1 << EOD
90 0.4640709429
110 0.5047790164
120 0.5250788487
140 0.5412652136
150 0.5510894353
170 0.5099754723
EOD

# mean over the ok runs of each design point
# columns: gait.stride_period[ms] mean_speed min_speed max_speed ok_runs runs all_period1(1/0/-1)
$series0 << EOD
90 0.4640709429 0.4640708547 0.4640710648 3 3 0
100 0.4848508814 0.4848508805 0.4848508834 3 3 1
110 0.5047790164 0.5047614965 0.5047889351 3 3 0
120 0.5250788487 0.5250559711 0.5251002466 3 3 0
130 0.539061135 0.5390354478 0.5390870682 3 3 1
140 0.5412652136 0.5410743846 0.541368977 3 3 0
150 0.5510894353 0.5503106981 0.55173156 3 3 0
160 0.5056968594 0.5056652941 0.505749853 3 3 1
170 0.5099754723 0.5099754723 0.5099754723 1 3 0
EOD

# runs with status 'unstable', at their speed (0 if none was recorded)
# columns: x speed_shown speed_recorded series
$unstable << EOD
80 0.07059262146 0.07059262146 0 # unstable
170 0.233881586 0.233881586 0 # unstable
180 0.05733647414 0.05733647414 0 # unstable
190 0.0236414004 0.0236414004 0 # unstable
200 0.02226717784 0.02226717784 0 # unstable
80 0.07058256893 0.07058256893 0 # unstable
180 0.1696906008 0.1696906008 0 # unstable
190 0.02364140432 0.02364140432 0 # unstable
200 0.02226717894 0.02226717894 0 # unstable
80 0.07055757529 0.07055757529 0 # unstable
170 0.2684269516 0.2684269516 0 # unstable
180 0.02562940069 0.02562940069 0 # unstable
190 0.02364140141 0.02364140141 0 # unstable
200 0.02226717882 0.02226717882 0 # unstable
EOD

# the design point with the highest mean speed over its ok runs
# columns: x mean_speed
$maximum << EOD
150 0.5510894353
EOD

set title "Fig. 4: speed vs stride period - study 'stride_period_paper_damping' (39 runs, 14 not ok)\nup to 3 runs per point; line: mean of the ok runs, bars: their min to max"
set xlabel "stride period [ms]   (gait.stride_period)"
set ylabel "speed [m/s]"
set grid lc rgb '#dddddd' lw 1
set offsets graph 0.04, graph 0.04, graph 0.08, graph 0.08
set xzeroaxis lt -1 lc rgb '#999999'
set label 2 "max 0.551 m/s at 150 ms" at first 150, first 0.5510894353 offset 2.2,1.4 left front font ',12'
set key at screen 0.5, screen 0.015 center bottom horizontal maxcols 2 box opaque spacing 1.2 width 2
set bmargin 7.5
plot $series0 using 1:2:3:4 with yerrorlines lw 2 pt 7 ps 1.2 lc rgb '#1f77b4' title "mean speed, ok runs", \
     $not_period1 using 1:2 with points pt 12 ps 2.4 lw 1.5 lc rgb '#444444' title 'not period-1', \
     $unstable using 1:2 with points pt 2 ps 1.8 lw 2.5 lc rgb '#d62728' title 'unstable run (0: no speed)', \
     $maximum using 1:2 with points pt 6 ps 3.5 lw 2.5 lc rgb '#000000' title 'maximum'
unset output
