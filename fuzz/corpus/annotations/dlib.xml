<?xml version='1.0' encoding='ISO-8859-1'?>
<?xml-stylesheet type='text/xsl' href='image_metadata_stylesheet.xsl'?>
<dataset>
<name>faces</name>
<images>
  <image file='2008_002470.jpg'>
    <box top='181' left='274' width='52' height='53'/>
    <box top='156' left='55' width='44' height='44' ignore='1'/>
  </image>
  <image file='/abs/2008_002506.jpg'>
  </image>
</images>
</dataset>
