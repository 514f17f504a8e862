# sprawl-sim figure 'stride_period' of study 'stride_period' (results: out/stride_period/results.json)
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
120 0.5420113737
160 0.476256967
170 0.4655665058
190 0.4409977795
200 0.426091827
EOD

# mean over the ok runs of each design point
# columns: gait.stride_period[ms] mean_speed min_speed max_speed ok_runs runs all_period1(1/0/-1)
$series0 << EOD
100 0.481053625 0.4810533914 0.4810537466 3 3 1
110 0.5173808856 0.517379775 0.5173817082 3 3 1
120 0.5420113737 0.5419283602 0.5420691174 3 3 0
130 0.508124539 0.5077988211 0.5087172019 3 3 1
140 0.4966444921 0.496591697 0.4967099386 3 3 1
150 0.4855494727 0.4854985824 0.4855758345 3 3 1
160 0.476256967 0.476133802 0.4764640671 3 3 0
170 0.4655665058 0.4655035549 0.4656434111 3 3 0
180 0.4550681929 0.455017399 0.4551005931 3 3 1
190 0.4409977795 0.4409309292 0.4411036937 3 3 0
200 0.426091827 0.4260245097 0.4261900097 3 3 0
EOD

# runs with status 'unstable', at their speed (0 if none was recorded)
# columns: x speed_shown speed_recorded series
$unstable << EOD
80 0.1530964467 0.1530964467 0 # unstable
90 0.1504219094 0.1504219094 0 # unstable
80 0.1514865663 0.1514865663 0 # unstable
90 0.1504212187 0.1504212187 0 # unstable
80 0.1514941015 0.1514941015 0 # unstable
90 0.1504428983 0.1504428983 0 # unstable
EOD

# the design point with the highest mean speed over its ok runs
# columns: x mean_speed
$maximum << EOD
120 0.5420113737
EOD

set title "Fig. 4: speed vs stride period - study 'stride_period' (39 runs, 6 not ok)\nup to 3 runs per point; line: mean of the ok runs, bars: their min to max"
set xlabel "stride period [ms]   (gait.stride_period)"
set ylabel "speed [m/s]"
set grid lc rgb '#dddddd' lw 1
set offsets graph 0.04, graph 0.04, graph 0.08, graph 0.08
set xzeroaxis lt -1 lc rgb '#999999'
set label 2 "max 0.542 m/s at 120 ms" at first 120, first 0.5420113737 offset 2.2,1.4 left front font ',12'
set key at screen 0.5, screen 0.015 center bottom horizontal maxcols 2 box opaque spacing 1.2 width 2
set bmargin 7.5
plot $series0 using 1:2:3:4 with yerrorlines lw 2 pt 7 ps 1.2 lc rgb '#1f77b4' title "mean speed, ok runs", \
     $not_period1 using 1:2 with points pt 12 ps 2.4 lw 1.5 lc rgb '#444444' title 'not period-1', \
     $unstable using 1:2 with points pt 2 ps 1.8 lw 2.5 lc rgb '#d62728' title 'unstable run (0: no speed)', \
     $maximum using 1:2 with points pt 6 ps 3.5 lw 2.5 lc rgb '#000000' title 'maximum'
unset output
