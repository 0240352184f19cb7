<?xml version="1.0" encoding="UTF-8" standalone="no" ?>
<package format="1" xmlns="https://wiki.freecad.org/Package_Metadata">
  <name>CoordAsm</name>
  <description>Design and verify coordinate-motion assemblies: split a solid into parts that come apart by exactly one motion, every part along its own direction.</description>
  <version>0.1.0</version>
  <date>2026-12-13</date>
  <maintainer email="coordasm@example.org">CoordAsm developers</maintainer>
  <license file="LICENSE">LGPL-2.1-or-later</license>
  <url type="repository" branch="main">https://github.com/coordasm/coordasm</url>
  <url type="readme">https://github.com/coordasm/coordasm/blob/main/README.md</url>
  <icon>Resources/icons/CoordAsm_Workbench.svg</icon>
  <freecadmin>0.20.0</freecadmin>
  <pythonmin>3.11</pythonmin>
  <content>
    <workbench>
      <name>CoordAsm</name>
      <classname>CoordAsmWorkbench</classname>
      <subdirectory>./</subdirectory>
      <icon>Resources/icons/CoordAsm_Workbench.svg</icon>
      <freecadmin>0.20.0</freecadmin>
      <pythonmin>3.11</pythonmin>
      <tag>assembly</tag>
      <tag>interlocking</tag>
      <tag>puzzle</tag>
      <tag>joinery</tag>
    </workbench>
  </content>
</package>
