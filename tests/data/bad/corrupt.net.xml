<?xml version="1.0"?>
<net version="1.9"><edge id="a" from="x"><lane id="a_0" index="0" speed="13" length="10" shape="0,0 10,0"/></ed