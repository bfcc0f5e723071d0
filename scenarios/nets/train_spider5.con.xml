<connections>
  <!-- netgenerate makes a spider net's centre node (A1) unregulated: SUMO
       drivers cross it without yielding to each other. These turn bans
       close it to through traffic (its arms end there). -->
  <delete from="B1A1" to="A1B2"/>
  <delete from="B1A1" to="A1B3"/>
  <delete from="B1A1" to="A1B4"/>
  <delete from="B1A1" to="A1B5"/>
  <delete from="B2A1" to="A1B1"/>
  <delete from="B2A1" to="A1B3"/>
  <delete from="B2A1" to="A1B4"/>
  <delete from="B2A1" to="A1B5"/>
  <delete from="B3A1" to="A1B1"/>
  <delete from="B3A1" to="A1B2"/>
  <delete from="B3A1" to="A1B4"/>
  <delete from="B3A1" to="A1B5"/>
  <delete from="B4A1" to="A1B1"/>
  <delete from="B4A1" to="A1B2"/>
  <delete from="B4A1" to="A1B3"/>
  <delete from="B4A1" to="A1B5"/>
  <delete from="B5A1" to="A1B1"/>
  <delete from="B5A1" to="A1B2"/>
  <delete from="B5A1" to="A1B3"/>
  <delete from="B5A1" to="A1B4"/>
</connections>
