<?xml version="1.0" encoding="UTF-8"?>
<!-- The .relume bundle (core/BUNDLE_FORMAT.md): magic "RELUME" 0x1A '\n' at offset 0. -->
<mime-info xmlns="http://www.freedesktop.org/standards/shared-mime-info">
  <mime-type type="application/x-relume-bundle">
    <comment>Relume relighting bundle</comment>
    <generic-icon name="image-x-generic"/>
    <magic priority="60">
      <match type="string" offset="0" value="RELUME\x1a\n"/>
    </magic>
    <glob pattern="*.relume"/>
  </mime-type>
</mime-info>
