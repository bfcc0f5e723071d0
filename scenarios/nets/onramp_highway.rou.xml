<routes>
  <!-- Highway traffic for highway_onramp_merge: Poisson arrivals (SUMO's
       seed) on both lanes of hw_in; the vTypes come from occloop's demand
       types (passenger, truck). -->
  <route id="highway" edges="hw_in hw_acc hw_out"/>
  <flow id="hw_car" type="occloop_passenger" route="highway" begin="0" end="120" period="exp(1.0)" departLane="random" departSpeed="max" departPos="base"/>
  <flow id="hw_truck" type="occloop_truck" route="highway" begin="0" end="120" period="exp(0.12)" departLane="0" departSpeed="max" departPos="base"/>
</routes>
