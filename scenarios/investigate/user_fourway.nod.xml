<nodes>
  <node id="C" x="0" y="0" type="priority"/>
  <node id="W" x="-200" y="0"/><node id="E" x="200" y="0"/>
  <node id="S" x="0" y="-150"/><node id="N" x="0" y="150"/>
</nodes>
