<connections>
  <crossing node="x" edges="xe ex" priority="true"/>
</connections>
